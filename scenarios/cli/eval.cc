// climbsim eval: scenarios x seeds x model sources, one `climbsim run`
// process per run (scenarios::Evaluate).

#include "scenarios/eval.h"

#include <fmt/format.h>

#include <filesystem>
#include <memory>

#include "command.h"
#include "common.h"

namespace climb::cli {
namespace {

void AddOptions(CLI::App* eval, scenarios::EvalOptions* args) {
  eval->add_option("scenarios", args->scenarios,
                   "scenario files or shipped scenario names")
      ->required();
  eval->add_option("--seeds", args->seeds,
                   "seeds: A..B, N, or a comma list like 1,3,5 or 1..3,7")
      ->required();
  eval->add_option("--models", args->models,
                   "model sources the planner sees, comma-separated: truth, "
                   "initial, tem, online (see run --model)")
      ->capture_default_str();
  eval->add_option("--out", args->out,
                   "output directory DIR (eval.json, runs/, logs/, work/)")
      ->required();
  eval->add_option("--shard", args->shard,
                   "i/n: run only the runs k (0-based, in list order) with "
                   "k % n == i. Default: the Slurm job array "
                   "(SLURM_ARRAY_TASK_ID - SLURM_ARRAY_TASK_MIN of "
                   "SLURM_ARRAY_TASK_COUNT), else every run");
  eval->add_flag("--resume", args->resume,
                 "skip runs with a valid result in DIR/runs; rerun the others "
                 "(interrupted, killed or corrupt)");
  eval->add_option("--jobs", args->jobs, "runs at a time")
      ->check(IntegerIn(
          1, scenarios::kMaxEvalJobs,
          fmt::format("an integer in 1..{}", scenarios::kMaxEvalJobs)))
      ->capture_default_str();
  eval->add_flag("--keep-work", args->keep_work,
                 "keep each run's output in DIR/work/<id> (kept anyway when "
                 "the run crashed)");
  eval->add_option("--time-limit", args->time_limit,
                   "seconds, passed to every run as --time-limit (0: the "
                   "run's default)")
      ->capture_default_str();
}

}  // namespace

Command AddEval(CLI::App& app) {
  auto args = std::make_shared<scenarios::EvalOptions>();
  CLI::App* eval = app.add_subcommand(
      "eval",
      "evaluate: run `climbsim run` for every scenario x seed x model "
      "source, each in its own process (--jobs at a time), and collect one "
      "result per run in DIR/runs/<scenario>__s<seed>__<model>.json (logs in "
      "DIR/logs). A failed climb is a result (exit 0); any crashed run "
      "exits 1. Splits into shards for a Slurm job array");
  AddOptions(eval, args.get());
  eval->footer(
      "Slurm: in a job array every task runs its shard into the same DIR, "
      "e.g.\n"
      "  #SBATCH --array=0-9\n"
      "  climbsim eval exp1 random --seeds 1..50 --out out/eval --jobs 4 "
      "--resume\n"
      "--resume lets a requeued task finish its shard; the array must be "
      "contiguous (no step). Each shard writes DIR/eval.shard-<i>-of-<n>.json "
      "(DIR/eval.json when not sharded). SIGINT/SIGTERM stop the running runs "
      "(no results for them) and exit 128+signal.");
  return {eval, [args] {
            // the runner of every run is this very program
            const std::filesystem::path runner =
                std::filesystem::read_symlink("/proc/self/exe");
            return scenarios::Evaluate(*args, runner, ResolveScenario);
          }};
}

}  // namespace climb::cli
