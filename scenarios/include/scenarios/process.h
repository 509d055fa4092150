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
  /// The child is killed (SIGKILL) when the caller dies, even by SIGKILL.
  bool die_with_parent{false};
  /// The child's signal mask; null: the caller's.
  const sigset_t* signal_mask{nullptr};
};

struct Process {
  pid_t pid{-1};
  int input{-1};  // the write end of the child's stdin (pipe_input), or -1
};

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
