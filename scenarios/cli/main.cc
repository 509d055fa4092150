// climbsim: the command-line front end of the testbed (design.md, "The CLI").
// Exit codes: 0 success (a failed climb is a result), 2 bad input, 1 crash.

#include <fmt/format.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <filesystem>

#include "command.h"
#include "common.h"

#ifndef CLIMBSIM_VERSION
#define CLIMBSIM_VERSION "dev"
#endif

namespace {

using namespace climb::cli;

// an unknown subcommand would otherwise read as "a subcommand is required"
bool KnownSubcommand(const CLI::App& app, int argc, char** argv) {
  if (argc < 2 || argv[1][0] == '-') return true;
  for (const CLI::App* sub : app.get_subcommands({}))
    if (sub->get_name() == argv[1]) return true;
  std::string names;
  for (const CLI::App* sub : app.get_subcommands({}))
    names += (names.empty() ? "" : ", ") + sub->get_name();
  fmt::print(stderr, "error: unknown subcommand '{}'; expected one of: {}\n",
             argv[1], names);
  return false;
}

// runs the parsed subcommand; what the user can fix exits 2, anything else
// is our bug
int Dispatch(const std::vector<Command>& commands) {
  try {
    for (const Command& c : commands)
      if (c.app->parsed()) return c.run();
  } catch (const Interrupted& i) {
    fmt::print(stderr,
               "\ninterrupted by signal {}: nothing was written under the "
               "output name\n",
               i.signal);
    return 128 + i.signal;
  } catch (const std::filesystem::filesystem_error& e) {
    // a folder that cannot be made, renamed or removed: the machine's
    // answer for a path the user chose (read-only, full, no permission)
    fmt::print(stderr,
               "error: {}; check that the folder exists, is writable and has "
               "space (or choose another output)\n",
               e.what());
    return kExitBadInput;
  } catch (const std::exception& e) {
    if (IsBadInput(e)) {
      fmt::print(stderr, "error: {}\n", e.what());
      return kExitBadInput;
    }
    fmt::print(stderr, "internal error: {}\n", e.what());
    return 1;
  }
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  // logs go to stderr; stdout carries the summary
  spdlog::set_default_logger(spdlog::stderr_color_st("climbsim"));
  spdlog::set_pattern("[%H:%M:%S.%e] %^%l%$ %v");

  CLI::App app{
      "climbsim: a simulation-in-the-loop testbed for biped climbing robots "
      "(Climbot-5D) on trusses.\nScenarios are YAML files (see "
      "scenarios/README.md) or the names of shipped ones (exp1, exp2, "
      "ladder, scaffold_bay, tower, girder, random, sweep)."};
  app.set_version_flag("--version", CLIMBSIM_VERSION);
  app.require_subcommand(1);
  bool verbose = false;
  app.add_flag("-v,--verbose", verbose, "log debug messages to stderr");
  const std::vector<Command> commands = AddCommands(app);

  if (!KnownSubcommand(app, argc, argv)) return kExitBadInput;
  CatchInterrupts();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : kExitBadInput;
  }
  if (verbose) spdlog::set_level(spdlog::level::debug);
  return Dispatch(commands);
}
