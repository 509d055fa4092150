#pragma once

// climbsim plan: plans a climb on a truss model (the scenario's true truss
// by default) and writes plan.json.

#include <CLI/CLI.hpp>
#include <string>

#include "planner/planner.h"

namespace climb::cli {

struct PlanArgs {
  std::string scenario{"exp1"};
  std::string members;  // truss.json; empty = the scenario's true truss
  std::string out;
  long long seed{-1};  // default: the scenario's
  double time_limit{60.0};
  long long max_checks{planner::PlannerOptions().max_validity_checks};
};

/// Adds the `plan` subcommand to `app`, parsing into *args.
CLI::App* AddPlanCommand(CLI::App& app, PlanArgs* args);

/// Runs it; returns the exit code (0 with or without a plan). Throws what
/// the loaders throw on bad input (see IsBadInput).
int RunPlan(const PlanArgs& args);

}  // namespace climb::cli
