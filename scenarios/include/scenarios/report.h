#pragma once

// Reports of a batch (`climbsim report`): a batch of runs (DIR/runs/*.json,
// one run record per run) summarized into success rates per model source with
// Wilson intervals, failure kinds, planning times and modelling error vs.
// outcome; writes summary.json, summary.csv, summary.md and (with gnuplot)
// plots/*.png.

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "scenarios/run_record.h"

namespace climb::scenarios {

struct ReportOptions {
  std::string dir;   // the batch folder, holding runs/*.json
  std::string out;   // output folder; empty = dir
  bool plots{true};  // false with --no-plots
};

/// What WriteReport wrote.
struct ReportOutput {
  std::string markdown;  // summary.md
  int runs{0};
  std::vector<std::string> written;  // files, relative to dir
  std::vector<std::string> skipped;  // result files left out, and why
  std::string dir;
};

/// Reads args.dir/runs/*.json, writes summary.json, summary.csv, summary.md
/// (each through a temporary name) and, with args.plots and gnuplot on the
/// PATH, plots/*.png with their .dat and .gp files into args.out (created
/// when missing). The model sources that eval was asked for
/// (args.dir/eval.json and eval.shard-*.json) are reported even when none
/// of their runs has a valid result. Throws UsageError on bad input (see
/// ReadResults and Summarize).
ReportOutput WriteReport(const ReportOptions& args);

/// A closed interval [lo, hi] of proportions.
struct Interval {
  double lo{0};
  double hi{1};
};

/// The Wilson score interval for `successes` of `runs` Bernoulli trials at
/// the normal quantile `z` (default: 95 %); none when runs == 0 (no trial
/// says nothing, not [0, 1]). lo is 0 exactly when successes == 0 and hi is
/// 1 exactly when successes == runs. Throws std::invalid_argument unless
/// 0 <= successes <= runs and z > 0.
std::optional<Interval> WilsonInterval(int successes, int runs,
                                       double z = 1.959963984540054);

/// The result files of a batch, sorted by file name.
struct ResultFiles {
  std::vector<RunRecord> results;
  std::vector<std::string> files;    // the path each result was read from
  std::vector<std::string> skipped;  // why a file is not among them
  /// the model sources eval was asked for (dir/eval.json and
  /// eval.shard-*.json), distinct; empty without such a file
  std::vector<std::string> asked_models;
};

/// Reads every dir/runs/*.json (names that start with '.' and runs still
/// being written are not *.json) and the model sources of dir/eval*.json.
/// A file that is not a valid run record (unreadable, truncated, of another
/// schema), or an eval*.json that cannot be read, is left out and named in
/// `skipped`. Throws UsageError when dir or dir/runs is not a folder, when
/// it holds no result file, or when none of them is valid.
ResultFiles ReadResults(const std::string& dir);

/// Throws UsageError naming `source` unless `result` names its scenario and
/// model source and its seed fits a long long (ParseRunRecord checked the
/// rest).
void ValidateResult(const RunRecord& result, const std::string& source);

/// The content of summary.json: per model source ("models", ordered as in
/// "model_order": truth, initial, tem, then the others alphabetically) the
/// runs, successes, rate, Wilson ci95, plan_rate (runs that found a plan),
/// failure kinds (crashes under "crash"), planning seconds (median, p90,
/// mean), plans found, median wall time and real-time factor and the mean
/// modelling error of successes vs. failures (each metric over the runs
/// that have it, counted in "measured"; max_axis_offset the mean of each
/// run's largest, largest_axis_offset the largest of all); over all runs
/// the scenarios, seed range, a few failure reasons per model and, per pair
/// of model sources, how many (scenario, seed) cases both ran and how many
/// of them differ in outcome. A value with nothing to measure (a rate over
/// no run, a mean over no value) is null, and the object's "null_reasons"
/// says why under its key. A source in `asked_models` (what eval was asked
/// for) without a result is a model of 0 runs, every rate null.
/// Deterministic: independent of the order of `results`, numbers rounded to
/// 6 significant digits. `sources` (parallel to `results`, optional) names
/// each result in error messages. Throws UsageError for an invalid result
/// (see ValidateResult), for two results of the same (scenario, seed,
/// model_source) (naming both) and when `results` is empty.
nlohmann::json Summarize(const std::vector<RunRecord>& results,
                         const std::vector<std::string>& sources = {},
                         const std::vector<std::string>& asked_models = {});

/// summary.csv: a header and one row per model, in model order:
/// model,runs,successes,rate,ci95_lo,ci95_hi,plan_found,plan_rate,
/// planning_median_s,planning_p90_s,top_failure,null_reasons. A value with
/// nothing to measure is an empty cell, and null_reasons names the empty
/// columns and why ("rate, ci95_lo, ci95_hi: no valid run result ...").
std::string SummaryCsv(const nlohmann::json& summary);

/// summary.md: the success table, the failure kinds per model, the
/// modelling error of successes vs. failures and the paired outcomes.
std::string SummaryMarkdown(const nlohmann::json& summary);

}  // namespace climb::scenarios
