// climbsim report: a batch of runs summarized (scenarios::WriteReport).

#include "scenarios/report.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <memory>

#include "command.h"
#include "common.h"

namespace climb::cli {
namespace {

int RunReport(const scenarios::ReportOptions& args) {
  const scenarios::ReportOutput report = scenarios::WriteReport(args);
  // the summary on stdout, what was written on stderr
  fmt::print("{}", report.markdown);
  for (const std::string& why : report.skipped)
    fmt::print(stderr, "report: warning: left out {}\n", why);
  fmt::print(stderr, "report: {} runs; wrote {} in {}\n", report.runs,
             fmt::format("{}", fmt::join(report.written, ", ")), report.dir);
  return 0;
}

}  // namespace

Command AddReport(CLI::App& app) {
  auto args = std::make_shared<scenarios::ReportOptions>();
  CLI::App* report = app.add_subcommand(
      "report",
      "summarize a batch of runs (DIR/runs/*.json): success rate per model "
      "source with 95% Wilson intervals, failure kinds, planning times, "
      "modelling error vs. outcome and paired outcomes; writes summary.json, "
      "summary.csv, summary.md and plots/*.png (gnuplot) and prints the "
      "Markdown");
  report->add_option("dir", args->dir, "batch folder holding runs/*.json")
      ->required();
  report->add_option("--out", args->out,
                     "output folder (default: DIR; created when missing)");
  report->add_flag_callback(
      "--no-plots", [args]() { args->plots = false; },
      "do not write plots/ (no gnuplot call)");
  return {report, [args] { return RunReport(*args); }};
}

}  // namespace climb::cli
