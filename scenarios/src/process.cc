#include "scenarios/process.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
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
  plan.output_fd = OpenOutput(spec.output);
  int pipe_fds[2] = {-1, -1};
  if (spec.pipe_input && ::pipe2(pipe_fds, O_CLOEXEC) != 0) {
    ::close(plan.output_fd);
    throw ProcessError(
        fmt::format("cannot run {}: pipe: {}", program, std::strerror(errno)));
  }
  plan.input_fd = pipe_fds[0];
  std::fflush(stdout);
  std::fflush(stderr);
  const pid_t pid = ::fork();
  if (pid == 0) BecomeChild(plan);
  const int fork_error = errno;
  ::close(plan.output_fd);
  if (pipe_fds[0] >= 0) ::close(pipe_fds[0]);
  if (pid < 0) {
    if (pipe_fds[1] >= 0) ::close(pipe_fds[1]);
    throw ProcessError(fmt::format("cannot run {}: fork: {}", program,
                                   std::strerror(fork_error)));
  }
  return {pid, pipe_fds[1]};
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
