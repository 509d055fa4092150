#include "scenarios/process.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cerrno>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace climb::scenarios {
namespace {

namespace fs = std::filesystem;

// Runs `script` under sh with its output relayed to an OutputLog on
// its file until the child's end closes; returns the child's wait status.
int RelayShell(const std::string& script, OutputLog& log) {
  ProcessSpec spec;
  spec.argv = {"sh", "-c", script};
  spec.pipe_output = true;
  const Process child = StartProcess(spec);
  log.Attach(child.output);
  // the child blocks once the pipe (64 kB) is full: it ends only if the
  // log keeps reading while it runs
  while (log.fd() >= 0) WaitAndDrain({&log}, -1, 5.0);
  return WaitProcess(child.pid);
}

TEST(OutputLog, CopiesAChildsOutputWhileItRunsAndKeepsItsLastLine) {
  const fs::path file = fs::temp_directory_path() /
                        ("climb_output_log_" + std::to_string(getpid()));
  OutputLog log(file);
  // 200 kB (three pipes' worth) on stdout, then the last words on stderr
  const int status = RelayShell(
      "head -c 200000 /dev/zero | tr '\\0' x; echo; "
      "echo 'climbsim run: cannot write out/plan.json' >&2; exit 2",
      log);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 2);
  EXPECT_EQ(log.write_error(), 0);
  EXPECT_EQ(log.LastLine(300), "climbsim run: cannot write out/plan.json");
  EXPECT_EQ(log.LastLine(12), "climbsim run...");
  std::ifstream in(file);
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_EQ(text.str(), std::string(200000, 'x') +
                            "\nclimbsim run: cannot write out/plan.json\n");
  fs::remove(file);
}

TEST(OutputLog, TheLastLineSurvivesAFileThatCannotBeWritten) {
  // /dev/full fails every write with ENOSPC, as a full disk does
  OutputLog log("/dev/full");
  RelayShell("echo started; echo 'No space left on device' >&2; exit 2", log);
  EXPECT_EQ(log.write_error(), ENOSPC);
  EXPECT_EQ(log.LastLine(300), "No space left on device");
}

TEST(OutputLog, AFileThatCannotBeCreatedIsNamed) {
  try {
    OutputLog log("/nonexistent-folder/run.log");
    FAIL() << "no error";
  } catch (const ProcessError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent-folder/run.log"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace climb::scenarios
