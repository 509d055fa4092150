#pragma once

// Child processes started from an argv vector (no shell, so no quoting):
// gnuplot for figures, ffmpeg for videos, `climbsim run` for eval's runs.

#include <signal.h>
#include <sys/types.h>

#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace climb::scenarios {

/// A program that could not be started: names it and why.
class ProcessError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The exit code of a child whose program could not be executed.
inline constexpr int kExitExecFailed = 127;

struct ProcessSpec {
  /// argv[0] is a path, or a program name looked up on PATH.
  std::vector<std::string> argv;
  /// The child's working folder; empty: the caller's.
  std::filesystem::path working_dir;
  /// The child's stdout and stderr go to this file (created or truncated);
  /// empty: /dev/null.
  std::filesystem::path output;
  /// stdin from a pipe whose write end is Process::input; else /dev/null.
  bool pipe_input{false};
  /// stdout and stderr to a pipe whose read end (non-blocking) is
  /// Process::output, for an OutputLog; `output` is then not used.
  bool pipe_output{false};
  /// The child is killed (SIGKILL) when the caller dies, even by SIGKILL.
  bool die_with_parent{false};
  /// The child's signal mask; null: the caller's.
  const sigset_t* signal_mask{nullptr};
};

struct Process {
  pid_t pid{-1};
  int input{-1};   // the write end of the child's stdin (pipe_input), or -1
  int output{-1};  // the read end of the child's output (pipe_output), or -1
};

/// A child's output (the read end of its pipe_output) copied to a log file
/// by the caller, which keeps the last few kB in memory: the child's last
/// words reach the caller even when the disk is too full to take them.
class OutputLog {
 public:
  /// Creates (truncates) `file`; throws ProcessError naming it and why.
  explicit OutputLog(const std::filesystem::path& file);
  ~OutputLog();
  OutputLog(const OutputLog&) = delete;
  OutputLog& operator=(const OutputLog&) = delete;

  /// Takes the pipe's read end (Process::output); the log closes it.
  void Attach(int pipe_fd);
  int fd() const { return pipe_fd_; }
  /// Copies what the pipe holds now to the file and the tail; false once
  /// the child's end is closed (or nothing is attached).
  bool Drain();
  /// The last non-empty line the child wrote, cut to `max_chars`.
  std::string LastLine(std::size_t max_chars) const;
  /// errno of the first write to the file that failed, or 0.
  int write_error() const { return write_error_; }

 private:
  int file_fd_{-1};
  int pipe_fd_{-1};
  int write_error_{0};
  std::string tail_;
};

/// Waits up to `seconds` for `wake_fd` (e.g. a signalfd) to become readable
/// or a log's pipe to have output, and drains the logs that have.
void WaitAndDrain(const std::vector<OutputLog*>& logs, int wake_fd,
                  double seconds);

/// Starts spec.argv. Throws ProcessError naming the program when it is not
/// found on PATH, the output file cannot be created or fork fails. When
/// exec itself fails the child writes why to its output and exits with
/// kExitExecFailed. The caller reaps the child (WaitProcess or waitpid).
Process StartProcess(const ProcessSpec& spec);

/// Waits for `pid` to end (retrying on EINTR); returns its wait status.
int WaitProcess(pid_t pid);

/// StartProcess, then WaitProcess: the wait status.
int RunProcess(const ProcessSpec& spec);

/// The path of an executable `name` in a folder of PATH ("" when none);
/// a name with a '/' is returned as it is when it is executable.
std::string FindProgram(const std::string& name);

/// "exited with code 2", "killed by signal 9 (Killed)".
std::string DescribeWaitStatus(int status);

/// True when the wait status is a normal exit with code 0.
bool Succeeded(int status);

}  // namespace climb::scenarios
