#pragma once

// Batch evaluation (`climbsim eval`): runs `climbsim run` over scenarios x
// seeds x model sources, one child process per run, and collects one result
// file per run:
//
//   DIR/eval.json          what was asked (command line, run list, shard)
//   DIR/runs/<id>.json     the run's RunRecord with eval's part (run_id,
//                          wall_seconds, log); a crashed run's record says so
//   DIR/logs/<id>.log      the run's stdout and stderr
//   DIR/work/<id>/         the run's --out (removed after a good run)
//
// Run ids are "<scenario-stem>__s<seed>__<model>". A run list can be split
// into shards (--shard i/n, or a Slurm job array) that write into the same
// DIR; an interrupted evaluation is finished with --resume.

#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <vector>

namespace climb::scenarios {

struct EvalOptions {
  /// Scenario files or shipped scenario names, in run-list order.
  std::vector<std::string> scenarios;
  /// "A..B", "N" or a comma list of those ("1,3,5", "1..3,7").
  std::string seeds;
  /// Comma list of model sources: truth, initial, tem.
  std::string models{"truth,initial,tem"};
  /// The output directory DIR.
  std::string out;
  /// "i/n"; empty = from the Slurm array variables, or the whole list.
  std::string shard;
  /// Skip runs that already have a valid result.
  bool resume{false};
  /// Child processes at a time, 1..64.
  int jobs{1};
  /// Keep DIR/work/<id> after a good run.
  bool keep_work{false};
  /// Seconds (<= 3600), passed to each run as --time-limit; 0 = the run's
  /// default.
  double time_limit{0};
};

/// Runs `climbsim run` processes of at most this many at a time.
inline constexpr int kMaxEvalJobs = 64;

/// One run of the list: `runner run <scenario> --seed <seed> --model <model>`.
struct RunSpec {
  std::string id;        // "<scenario-stem>__s<seed>__<model>"
  std::string scenario;  // the scenario argument as given
  std::string model;     // truth | initial | tem
  long long seed{0};
};

/// Parses --seeds: "A..B" (A <= B), "N", or a comma list of those, in the
/// order written. Seeds are in 0..4294967295 (as for `run --seed`). Throws
/// UsageError naming the text on anything else (an empty range, a sign, a stray
/// character, a list of more than 100000 seeds).
std::vector<long long> ParseSeeds(const std::string& text);

/// Parses --models: a comma list of truth, initial, tem. Throws UsageError
/// naming the value and the allowed ones.
std::vector<std::string> ParseModels(const std::string& text);

/// The run list: for each scenario (in order), each seed (in order), each
/// model (in order). The id's scenario part is the file stem of the
/// argument ("scenarios/random.yaml" and "random" both give "random").
/// Throws UsageError when two runs get the same id (scenario arguments with
/// the same stem, a repeated seed or model) or a model is not allowed.
std::vector<RunSpec> ExpandRuns(const std::vector<std::string>& scenarios,
                                const std::vector<long long>& seeds,
                                const std::vector<std::string>& models);

/// Shard i of n holds the runs whose 0-based index k in the full list has
/// k % n == i.
struct Shard {
  int index{0};
  int count{1};
};

/// Parses --shard "i/n" (0 <= i < n). When `text` is empty: the Slurm job
/// array from `env` (i = (SLURM_ARRAY_TASK_ID - MIN) / STEP, MIN defaulting
/// to 0 and STEP to 1; n = SLURM_ARRAY_TASK_COUNT), or {0, 1} when
/// SLURM_ARRAY_TASK_ID is not set. Throws UsageError naming the option or
/// the variable and its value when a value is malformed, or when the task
/// ids are not MIN, MIN + STEP, ..., MAX (a list of ids): then every task
/// of the array stops, so that no shard runs while another is lost.
Shard ParseShard(const std::string& text,
                 const std::map<std::string, std::string>& env);

/// The runs of `runs` that belong to `shard`, in list order.
std::vector<RunSpec> SelectShard(const std::vector<RunSpec>& runs, Shard shard);

/// True when `file` is a run record (ReadRunRecord) with eval's part and
/// run_id == `run_id`. False for a missing, truncated or foreign file.
bool ValidResult(const std::filesystem::path& file, const std::string& run_id);

/// The engine behind RunEval: expands and shards the run list, runs each
/// run of the shard as `runner run ...` in its own child process (at most
/// args.jobs at a time, started in list order) and writes its result.
/// `resolve_scenario` maps a scenario argument to a file and throws
/// UsageError when there is none.
///
/// Returns 0 when every run of the shard has a result (a failed climb is a
/// result), 1 when any run crashed, 2 when a run exited with code 2 (bad
/// input) -- counting the results kept from earlier attempts by --resume --,
/// 128 + signal when eval was interrupted by SIGINT or SIGTERM (running
/// children get SIGTERM; their runs get no result). Throws UsageError on bad
/// input: options, environment, scenarios, or results in DIR/runs without
/// --resume.
int Evaluate(
    const EvalOptions& args, const std::filesystem::path& runner,
    const std::function<std::string(const std::string&)>& resolve_scenario);

}  // namespace climb::scenarios
