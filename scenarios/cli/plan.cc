// climbsim plan: plans a climb on a truss model (the scenario's true truss
// by default) and writes plan.json.

#include <fmt/format.h>

#include <limits>
#include <memory>

#include "command.h"
#include "common.h"
#include "models/truss.h"
#include "planner/motion.h"
#include "planner/planner.h"
#include "scenarios/output_dir.h"
#include "scenarios/run.h"

namespace climb::cli {
namespace {

struct PlanArgs {
  std::string scenario{kDefaultScenario};
  std::string members;  // truss.json; empty = the scenario's true truss
  std::string out;
  long long seed{-1};  // default: the scenario's
  double time_limit{60.0};
  long long max_checks{planner::PlannerOptions().max_validity_checks};
};

void AddOptions(CLI::App* plan, PlanArgs* args) {
  plan->add_option("scenario", args->scenario,
                   "scenario file or shipped scenario name")
      ->capture_default_str();
  plan->add_option("--members", args->members,
                   "truss model to plan on (truss.json schema; default: the "
                   "scenario's true truss)");
  plan->add_option("--out", args->out, "output directory (plan.json)")
      ->required();
  plan->add_option("--seed", args->seed,
                   "the scenario's seed, as for `run`: the planner's, and the "
                   "truss's for a generator without a seed of its own "
                   "(default: the scenario's seed)")
      ->check(IntegerIn(0, std::numeric_limits<std::uint32_t>::max(),
                        "an integer in 0..4294967295"));
  plan->add_option("--time-limit", args->time_limit,
                   "seconds for the whole search")
      ->capture_default_str();
  plan->add_option("--max-checks", args->max_checks,
                   "validity checks for the whole search (its budget)")
      ->check(IntegerIn(1, 1000000000, "an integer in 1..1000000000"))
      ->capture_default_str();
}

void PrintPlan(const planner::PlanResult& result,
               const scenarios::Scenario& sc) {
  const auto& st = result.statistics;
  if (result.found) {
    fmt::print("plan for '{}' (seed {}): {} steps over {} grasps in {:.3f} s\n",
               sc.name, sc.seed, result.steps.size(), result.grasps.size(),
               st.total_seconds);
    for (const auto& g : result.grasps)
      fmt::print("  gripper {} on {} at s = {:.3f} m, angle {:.3f} rad\n",
                 g.gripper, g.member, g.s, g.angle);
  } else {
    fmt::print("no plan for '{}' (seed {}) after {:.3f} s: {}\n", sc.name,
               sc.seed, st.total_seconds, result.reason);
  }
  fmt::print(
      "  search: {} grasp candidates, {} nodes, {} edges, {} OMPL calls ({} "
      "failed)\n",
      st.grasp_candidates, st.graph_nodes, st.graph_edges, st.ompl_calls,
      st.edges_failed);
}

int RunPlan(const PlanArgs& args) {
  if (!(args.time_limit > 0 && args.time_limit <= 3600)) {
    throw UsageError(fmt::format(
        "--time-limit {}: expected 0 < seconds <= 3600", args.time_limit));
  }
  // --seed is the scenario's seed, as for `run`: a sweep's run and its plan
  // of one seed are on the same truss
  const scenarios::Scenario sc =
      args.seed >= 0
          ? Load(args.scenario, static_cast<std::uint64_t>(args.seed))
          : Load(args.scenario);
  const models::Truss truss =
      args.members.empty() ? sc.truss : models::ReadTrussFile(args.members);
  // one OMPL seed per process, before any OMPL object exists
  planner::SeedOmpl(static_cast<std::uint32_t>(sc.seed));
  scenarios::StagedOutputDir out(args.out);

  planner::PlannerOptions options;
  options.time_limit = args.time_limit;
  options.max_validity_checks = args.max_checks;
  const planner::PlanResult result =
      scenarios::PlanOnTruss(sc, truss, options, args.members);
  out.WriteFile("plan.json",
                scenarios::PlanFileJson(
                    result, sc, args.members.empty() ? "truth" : args.members));
  out.Commit();
  PrintPlan(result, sc);
  fmt::print("wrote {}\n", (out.final_dir() / "plan.json").string());
  return 0;
}

}  // namespace

Command AddPlan(CLI::App& app) {
  auto args = std::make_shared<PlanArgs>();
  CLI::App* plan = app.add_subcommand(
      "plan",
      "plan a climb from the scenario's start to its goal on a truss model "
      "(grasp sequence + collision-free joint waypoints) and write plan.json; "
      "no plan is a result (exit 0, the reason in plan.json)");
  AddOptions(plan, args.get());
  return {plan, [args] { return RunPlan(*args); }};
}

}  // namespace climb::cli
