#include "scenarios/process.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <poll.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <sstream>

namespace climb::scenarios {

namespace fs = std::filesystem;

namespace {

// Everything the child needs, prepared before fork() so that the child
// makes only async-signal-safe calls.
struct ChildPlan {
  std::vector<char*> argv;
  int output_fd{-1};
  int input_fd{-1};  // the read end of the pipe, or -1 for /dev/null
  pid_t parent{0};
  const ProcessSpec* spec{nullptr};
  std::string exec_error;
};

[[noreturn]] void BecomeChild(const ChildPlan& plan) {
  if (plan.spec->die_with_parent) {
    // if the parent died before the prctl, the signal would never come
    prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (getppid() != plan.parent) _exit(kExitExecFailed);
  }
  dup2(plan.output_fd, STDOUT_FILENO);
  dup2(plan.output_fd, STDERR_FILENO);
  if (plan.input_fd >= 0) {
    dup2(plan.input_fd, STDIN_FILENO);
  } else {
    const int null = open("/dev/null", O_RDONLY);
    if (null >= 0) dup2(null, STDIN_FILENO);
  }
  if (plan.spec->signal_mask)
    pthread_sigmask(SIG_SETMASK, plan.spec->signal_mask, nullptr);
  if (!plan.spec->working_dir.empty() &&
      chdir(plan.spec->working_dir.c_str()) != 0)
    _exit(kExitExecFailed);
  execv(plan.argv[0], plan.argv.data());
  const ssize_t ignored =
      write(STDERR_FILENO, plan.exec_error.data(), plan.exec_error.size());
  (void)ignored;
  _exit(kExitExecFailed);
}

int OpenOutput(const fs::path& output) {
  const int fd = output.empty()
                     ? ::open("/dev/null", O_WRONLY | O_CLOEXEC)
                     : ::open(output.c_str(),
                              O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) {
    throw ProcessError(fmt::format(
        "cannot create {}: {}", output.empty() ? "/dev/null" : output.string(),
        std::strerror(errno)));
  }
  return fd;
}

}  // namespace

std::string FindProgram(const std::string& name) {
  if (name.empty()) return "";
  if (name.find('/') != std::string::npos)
    return ::access(name.c_str(), X_OK) == 0 ? name : "";
  const char* path = std::getenv("PATH");
  std::istringstream dirs(path ? path : "/usr/local/bin:/usr/bin:/bin");
  for (std::string dir; std::getline(dirs, dir, ':');) {
    const fs::path candidate = fs::path(dir.empty() ? "." : dir) / name;
    if (::access(candidate.c_str(), X_OK) == 0 && !fs::is_directory(candidate))
      return candidate.string();
  }
  return "";
}

Process StartProcess(const ProcessSpec& spec) {
  if (spec.argv.empty()) throw ProcessError("StartProcess: an empty argv");
  const std::string program = FindProgram(spec.argv[0]);
  if (program.empty()) {
    throw ProcessError(
        fmt::format("cannot run {}: not found on PATH", spec.argv[0]));
  }
  std::vector<std::string> args = spec.argv;
  args[0] = program;
  ChildPlan plan;
  for (std::string& a : args) plan.argv.push_back(a.data());
  plan.argv.push_back(nullptr);
  plan.parent = ::getpid();
  plan.spec = &spec;
  plan.exec_error = fmt::format("cannot execute {}\n", program);
  // out_fds: the child's output pipe (pipe_output), read end first
  int in_fds[2] = {-1, -1};
  int out_fds[2] = {-1, -1};
  const auto close_all = [&] {
    for (int fd : {in_fds[0], in_fds[1], out_fds[0], out_fds[1]})
      if (fd >= 0) ::close(fd);
  };
  if ((spec.pipe_input && ::pipe2(in_fds, O_CLOEXEC) != 0) ||
      (spec.pipe_output && ::pipe2(out_fds, O_CLOEXEC) != 0)) {
    const int pipe_error = errno;
    close_all();
    throw ProcessError(fmt::format("cannot run {}: pipe: {}", program,
                                   std::strerror(pipe_error)));
  }
  if (spec.pipe_output) {
    ::fcntl(out_fds[0], F_SETFL, O_NONBLOCK);
    plan.output_fd = out_fds[1];
  } else {
    try {
      plan.output_fd = OpenOutput(spec.output);
    } catch (...) {
      close_all();
      throw;
    }
  }
  plan.input_fd = in_fds[0];
  std::fflush(stdout);
  std::fflush(stderr);
  const pid_t pid = ::fork();
  if (pid == 0) BecomeChild(plan);
  const int fork_error = errno;
  if (!spec.pipe_output) ::close(plan.output_fd);
  const Process started{pid, in_fds[1], out_fds[0]};
  in_fds[1] = out_fds[0] = -1;  // the caller's now
  close_all();                  // the child's ends
  if (pid < 0) {
    for (int fd : {started.input, started.output})
      if (fd >= 0) ::close(fd);
    throw ProcessError(fmt::format("cannot run {}: fork: {}", program,
                                   std::strerror(fork_error)));
  }
  return started;
}

OutputLog::OutputLog(const fs::path& file) : file_fd_(OpenOutput(file)) {}

OutputLog::~OutputLog() {
  if (pipe_fd_ >= 0) ::close(pipe_fd_);
  ::close(file_fd_);
}

void OutputLog::Attach(int pipe_fd) {
  if (pipe_fd_ >= 0) ::close(pipe_fd_);
  pipe_fd_ = pipe_fd;
}

bool OutputLog::Drain() {
  // enough for the last line of any message worth quoting
  constexpr std::size_t kTailBytes = 4096;
  char buffer[4096];
  while (pipe_fd_ >= 0) {
    const ssize_t n = ::read(pipe_fd_, buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) return true;
    if (n <= 0) {  // the child's end is closed (or the pipe broke)
      ::close(pipe_fd_);
      pipe_fd_ = -1;
      break;
    }
    // a write the file cannot take is remembered, and the tail kept
    for (ssize_t done = 0; done < n && write_error_ == 0;) {
      const ssize_t w = ::write(file_fd_, buffer + done, n - done);
      if (w < 0 && errno == EINTR) continue;
      if (w < 0) write_error_ = errno;
      done += w < 0 ? 0 : w;
    }
    tail_.append(buffer, static_cast<std::size_t>(n));
    if (tail_.size() > kTailBytes) tail_.erase(0, tail_.size() - kTailBytes);
  }
  return false;
}

std::string OutputLog::LastLine(std::size_t max_chars) const {
  std::string text = tail_;
  while (!text.empty() && std::isspace(static_cast<unsigned char>(text.back())))
    text.pop_back();
  std::string line = text.substr(text.find_last_of('\n') + 1);
  if (line.size() > max_chars) line = line.substr(0, max_chars) + "...";
  return line;
}

void WaitAndDrain(const std::vector<OutputLog*>& logs, int wake_fd,
                  double seconds) {
  std::vector<pollfd> fds;
  std::vector<OutputLog*> polled;
  if (wake_fd >= 0) fds.push_back({wake_fd, POLLIN, 0});
  for (OutputLog* log : logs) {
    if (log->fd() < 0) continue;
    fds.push_back({log->fd(), POLLIN, 0});
    polled.push_back(log);
  }
  const int ready = ::poll(fds.data(), fds.size(),
                           static_cast<int>(std::lround(seconds * 1000)));
  if (ready <= 0) return;  // time-out, or a signal (EINTR): look again
  const std::size_t first = wake_fd >= 0 ? 1 : 0;
  for (std::size_t i = first; i < fds.size(); ++i)
    if (fds[i].revents != 0) polled[i - first]->Drain();
}

int WaitProcess(pid_t pid) {
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) {
      throw ProcessError(
          fmt::format("waitpid {}: {}", pid, std::strerror(errno)));
    }
  }
  return status;
}

int RunProcess(const ProcessSpec& spec) {
  const Process p = StartProcess(spec);
  if (p.input >= 0) ::close(p.input);
  return WaitProcess(p.pid);
}

std::string DescribeWaitStatus(int status) {
  if (WIFEXITED(status))
    return fmt::format("exited with code {}", WEXITSTATUS(status));
  if (WIFSIGNALED(status)) {
    return fmt::format("killed by signal {} ({})", WTERMSIG(status),
                       strsignal(WTERMSIG(status)));
  }
  return fmt::format("ended with wait status {}", status);
}

bool Succeeded(int status) {
  return WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

}  // namespace climb::scenarios
