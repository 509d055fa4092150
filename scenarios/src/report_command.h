#pragma once

// climbsim report: summarizes a batch of runs (DIR/runs/*.json, one result
// file per run) into success rates per model source with Wilson intervals,
// failure kinds, planning times and modelling error vs. outcome; writes
// summary.json, summary.csv, summary.md and (with gnuplot) plots/*.png.

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace climb::cli {

struct ReportArgs {
  std::string dir;   // the batch folder, holding runs/*.json
  std::string out;   // output folder; empty = dir
  bool plots{true};  // false with --no-plots
};

/// Adds the `report` subcommand to `app`, parsing into *args.
CLI::App* AddReportCommand(CLI::App& app, ReportArgs* args);

/// Reads args.dir/runs/*.json, writes summary.json, summary.csv, summary.md
/// (each through a temporary name) and, with args.plots and gnuplot on the
/// PATH, plots/*.png with their .dat and .gp files into args.out (created
/// when missing). Prints the Markdown to stdout and what it wrote to stderr.
/// Returns the exit code (0). Throws UsageError on bad input (see
/// ReadResults and Summarize).
int RunReport(const ReportArgs& args);

/// A closed interval [lo, hi] of proportions.
struct Interval {
  double lo{0};
  double hi{1};
};

/// The Wilson score interval for `successes` of `runs` Bernoulli trials at
/// the normal quantile `z` (default: 95 %). {0, 1} when runs == 0; lo is 0
/// exactly when successes == 0 and hi is 1 exactly when successes == runs.
/// Throws std::invalid_argument unless 0 <= successes <= runs and z > 0.
Interval WilsonInterval(int successes, int runs, double z = 1.959963984540054);

/// The result files of a batch, sorted by file name.
struct ResultFiles {
  std::vector<nlohmann::json> results;
  std::vector<std::string> files;  // the path each result was read from
};

/// Reads every dir/runs/*.json, skipping names that start with '.' or end in
/// ".tmp" (runs still being written). Throws UsageError when dir or
/// dir/runs is not a folder, when it holds no result file, or when a file
/// cannot be read or is not valid JSON (naming the file).
ResultFiles ReadResults(const std::string& dir);

/// Throws UsageError naming `source` unless `result` is an object with
/// "scenario" (non-empty string), "seed" (non-negative integer),
/// "model_source" (non-empty string) and "outcome" ("success", "failure"
/// or "crash"). Other fields are optional: a missing, null or mistyped one
/// is left out of the statistics that use it.
void ValidateResult(const nlohmann::json& result, const std::string& source);

/// The content of summary.json: per model source ("models", ordered as in
/// "model_order": truth, initial, tem, then the others alphabetically) the
/// runs, successes, rate, Wilson ci95, failure kinds (crashes under
/// "crash"), planning seconds (median, p90, mean), plans found, median wall
/// time and real-time factor and the mean modelling error of successes vs.
/// failures; over all runs the scenarios, seed range, a few failure
/// reasons per model and, per pair of model sources, how many
/// (scenario, seed) cases both ran and how many of them differ in outcome.
/// Deterministic: independent of the order of `results`, numbers rounded to
/// 6 significant digits. `sources` (parallel to `results`, optional) names
/// each result in error messages. Throws UsageError for an invalid result
/// (see ValidateResult), for two results of the same (scenario, seed,
/// model_source) (naming both) and when `results` is empty.
nlohmann::json Summarize(const std::vector<nlohmann::json>& results,
                         const std::vector<std::string>& sources = {});

/// summary.csv: a header and one row per model, in model order:
/// model,runs,successes,rate,ci95_lo,ci95_hi,plan_found,planning_median_s,
/// planning_p90_s,top_failure (empty cells for what is unknown).
std::string SummaryCsv(const nlohmann::json& summary);

/// summary.md: the success table, the failure kinds per model, the
/// modelling error of successes vs. failures and the paired outcomes.
std::string SummaryMarkdown(const nlohmann::json& summary);

}  // namespace climb::cli
