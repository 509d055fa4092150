#pragma once

// The climbsim subcommands. Each file of this folder defines one Add*
// function that adds its subcommand to the app and returns what runs it;
// main() registers them all the same way and runs the one that was parsed.

#include <CLI/CLI.hpp>
#include <functional>
#include <vector>

namespace climb::cli {

/// A registered subcommand: its parser and what runs it once parsed
/// (returns the exit code; throws on errors, which main() reports).
struct Command {
  CLI::App* app{nullptr};
  std::function<int()> run;
};

Command AddScene(CLI::App& app);
Command AddDataset(CLI::App& app);
Command AddMap(CLI::App& app);
Command AddModel(CLI::App& app);
Command AddPlan(CLI::App& app);
Command AddRun(CLI::App& app);
Command AddEval(CLI::App& app);
Command AddReport(CLI::App& app);

/// Every subcommand, in the order `climbsim --help` lists them.
inline std::vector<Command> AddCommands(CLI::App& app) {
  return {AddScene(app), AddDataset(app), AddMap(app),  AddModel(app),
          AddPlan(app),  AddRun(app),     AddEval(app), AddReport(app)};
}

}  // namespace climb::cli
