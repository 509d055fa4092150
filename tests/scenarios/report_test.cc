#include "scenarios/report.h"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "scenarios/process.h"
#include "scenarios/run_record.h"
#include "scenarios/scenario.h"

namespace climb::scenarios {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr double kEps = std::numeric_limits<double>::epsilon();
// reference values quoted to 4 decimals are off by at most half a unit in
// the last place
constexpr double kFourDecimals = 0.5e-4;
// summary.json rounds to 6 significant digits: a relative error of at most
// 5e-7 (1e-6 leaves room for the rounding of the reference itself)
constexpr double kSixDigits = 1e-6;

bool Contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

// a minimal valid result; `extra` is merged in (null removes a key)
json Result(const std::string& scenario, int seed, const std::string& model,
            const std::string& outcome, const json& extra = json::object()) {
  json r = {{"run_id", fmt::format("{}__s{}__{}", scenario, seed, model)},
            {"scenario", scenario},
            {"seed", seed},
            {"model_source", model},
            {"outcome", outcome}};
  r.merge_patch(extra);
  return r;
}

json Failure(const std::string& kind, const std::string& reason) {
  return {{"failure", {{"kind", kind}, {"step", 2}, {"reason", reason}}},
          {"failure_reason", reason}};
}

json Planned(double seconds, bool found = true) {
  return {{"plan", {{"found", found}, {"seconds", seconds}}}};
}

json Merged(json a, const json& b) {
  a.merge_patch(b);
  return a;
}

// The run record of a test result: the parts it gives start from their
// defaults, the others are absent, and eval's part is there when it has a
// run_id; a modelling metric it does not give is null with a reason.
RunRecord ToRecord(const json& result) {
  json full = json::parse(RunRecordToJson(RunRecord{}));
  RunRecord defaults;
  defaults.plan.emplace();
  defaults.modelling.emplace();
  defaults.execution.emplace();
  defaults.failure.emplace();
  defaults.eval.emplace();
  const json parts = json::parse(RunRecordToJson(defaults));
  for (const char* part : {"plan", "modelling", "execution", "failure"}) {
    if (result.contains(part) && result[part].is_object())
      full[part] = parts[part];
  }
  if (result.contains("run_id")) {
    for (const char* key : {"run_id", "wall_seconds", "log"})
      full[key] = parts[key];
  }
  full.merge_patch(result);
  // a metric the test leaves null has a reason, as in every valid record
  if (full["modelling"].is_object()) {
    json& m = full["modelling"];
    for (const auto& [name, metric] : QualityMetrics()) {
      if (m[name].is_null() && !m["null_reasons"].contains(name))
        m["null_reasons"][name] = "not given in this test";
    }
  }
  return ParseRunRecord(full.dump(), "test result");
}

std::vector<RunRecord> ToRecords(const std::vector<json>& results) {
  std::vector<RunRecord> records;
  for (const json& r : results) records.push_back(ToRecord(r));
  return records;
}

json Summarize(const std::vector<json>& results,
               const std::vector<std::string>& sources = {}) {
  return scenarios::Summarize(ToRecords(results), sources);
}

// the message of the UsageError that summarizing `results` throws
std::string ErrorOf(const std::vector<json>& results,
                    const std::vector<std::string>& sources = {}) {
  try {
    Summarize(results, sources);
  } catch (const UsageError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no UsageError";
  return "";
}

// a fresh empty folder under the system's temporary folder
fs::path TempDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() /
                       fmt::format("climb_report_test_{}_{}", getpid(), name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

void WriteFile(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

std::string ReadFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// a batch of three model sources over two scenarios, crafted so that every
// statistic below has a known value
std::vector<json> Batch() {
  const json tem_modelling = {{"modelling",
                               {{"mean_midpoint_distance", 0.010},
                                {"mean_relative_length_error", 0.02},
                                {"mean_axis_offset", 0.003},
                                {"max_axis_offset", 0.008},
                                {"recall", 1.0},
                                {"precision", 1.0}}}};
  const auto modelled = [](double midpoint, double recall,
                           double max_axis_offset = 0) {
    return json{{"modelling",
                 {{"mean_midpoint_distance", midpoint},
                  {"mean_relative_length_error", 0.05},
                  {"max_axis_offset", max_axis_offset},
                  {"recall", recall}}}};
  };
  return {
      // truth: 3 of 4 succeed; planning 1, 2, 3, 4 s
      Result("random", 0, "truth", "success", Planned(1.0)),
      Result("random", 1, "truth", "success", Planned(2.0)),
      Result("random", 2, "truth", "success", Planned(4.0)),
      Result("ladder", 7, "truth", "failure",
             Merged(Failure("goal not reached", "goal not reached: 40 mm off"),
                    Planned(3.0))),
      // tem: 1 success, 2 missed grasps, 1 collision, 1 crash
      Result("random", 0, "tem", "success",
             Merged(tem_modelling, Planned(10.0))),
      Result("random", 1, "tem", "failure",
             Merged(Merged(Failure("missed grasp", "missed grasp at step 2"),
                           modelled(0.030, 0.9, 0.012)),
                    Planned(20.0))),
      Result("random", 2, "tem", "failure",
             Merged(Failure("missed grasp", "missed grasp at step 2"),
                    modelled(0.050, 0.7, 0.030))),
      Result("ladder", 7, "tem", "failure",
             Failure("collision", "collision of link3 with m2")),
      Result("ladder", 8, "tem", "crash",
             Merged(modelled(0.5, 0.1), {{"failure_reason", "exit code 139"}})),
      // a model given by its file, sorted after truth, initial and tem
      Result("random", 0, "/models/a.json", "success"),
      Result("random", 0, "initial", "failure", {{"failure", nullptr}}),
  };
}

// ------------------------------------------------------ WilsonInterval --

// the interval of runs > 0 trials, which has one
Interval Wilson(int successes, int runs, double z = 1.959963984540054) {
  const std::optional<Interval> ci = WilsonInterval(successes, runs, z);
  EXPECT_TRUE(ci) << successes << "/" << runs;
  return ci.value_or(Interval{});
}

TEST(Report, WilsonIntervalMatchesKnownValues) {
  // 95% Wilson intervals computed independently (Python, the textbook
  // formula) and quoted to 4 decimals
  const Interval a = Wilson(8, 10);
  EXPECT_NEAR(a.lo, 0.4902, kFourDecimals);
  EXPECT_NEAR(a.hi, 0.9433, kFourDecimals);
  const Interval b = Wilson(0, 10);
  EXPECT_EQ(b.lo, 0.0);  // exact by construction
  EXPECT_NEAR(b.hi, 0.2775, kFourDecimals);
  const Interval c = Wilson(10, 10);
  EXPECT_NEAR(c.lo, 0.7225, kFourDecimals);
  EXPECT_EQ(c.hi, 1.0);  // the formula gives 1 - 1 ulp; we pin it
  const Interval d = Wilson(1, 3);
  EXPECT_NEAR(d.lo, 0.0615, kFourDecimals);
  EXPECT_NEAR(d.hi, 0.7923, kFourDecimals);
  // no runs: nothing is known, so there is no interval (it was [0, 1])
  EXPECT_FALSE(WilsonInterval(0, 0));
}

TEST(Report, WilsonIntervalContainsTheRateAndIsMonotone) {
  for (int n : {1, 2, 5, 10, 37, 100, 1000}) {
    Interval previous{-1, -1};
    for (int k = 0; k <= n; ++k) {
      const Interval ci = Wilson(k, n);
      const double p = static_cast<double>(k) / n;
      EXPECT_LE(0.0, ci.lo);
      EXPECT_LE(ci.lo, p) << k << "/" << n;
      EXPECT_LE(p, ci.hi) << k << "/" << n;
      EXPECT_LE(ci.hi, 1.0);
      // one more success moves both bounds up
      EXPECT_GT(ci.lo, previous.lo - (k == 0 ? 1 : 0)) << k << "/" << n;
      EXPECT_GT(ci.hi, previous.hi) << k << "/" << n;
      // symmetric under swapping successes and failures; a few ulps of 1
      // from the subtraction 1 - hi
      const Interval mirror = Wilson(n - k, n);
      EXPECT_NEAR(ci.lo, 1 - mirror.hi, 4 * kEps) << k << "/" << n;
      previous = ci;
    }
  }
  // the same rate over more runs narrows the interval
  double width = 1;
  for (int n : {10, 100, 1000}) {
    const Interval ci = Wilson(n / 2, n);
    EXPECT_LT(ci.hi - ci.lo, width);
    width = ci.hi - ci.lo;
  }
  // a larger z widens it
  const Interval z1 = Wilson(8, 10, 1.0);
  EXPECT_GT(z1.lo, Wilson(8, 10).lo);
}

TEST(Report, WilsonIntervalRejectsImpossibleCounts) {
  EXPECT_THROW(WilsonInterval(11, 10), std::invalid_argument);
  EXPECT_THROW(WilsonInterval(-1, 10), std::invalid_argument);
  EXPECT_THROW(WilsonInterval(0, -1), std::invalid_argument);
  EXPECT_THROW(WilsonInterval(1, 2, 0.0), std::invalid_argument);
  try {
    WilsonInterval(11, 10);
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()),
              "WilsonInterval: successes = 11, runs = 10: expected 0 <= "
              "successes <= runs");
  }
}

// ----------------------------------------------------------- Summarize --

TEST(Report, SummarizeCountsRatesAndFailureKinds) {
  const json s = Summarize(Batch());
  EXPECT_EQ(s["runs"], 11);
  EXPECT_EQ(s["model_order"],
            json({"truth", "initial", "tem", "/models/a.json"}));
  EXPECT_EQ(s["scenarios"], json({"ladder", "random"}));
  EXPECT_EQ(s["seeds"], json({0, 8}));

  const json& truth = s["models"]["truth"];
  EXPECT_EQ(truth["runs"], 4);
  EXPECT_EQ(truth["successes"], 3);
  EXPECT_EQ(truth["plan_found"], 4);
  EXPECT_NEAR(truth["rate"].get<double>(), 0.75, kEps);
  const Interval ci = Wilson(3, 4);
  EXPECT_NEAR(truth["ci95"][0].get<double>(), ci.lo, kSixDigits * ci.lo);
  EXPECT_NEAR(truth["ci95"][1].get<double>(), ci.hi, kSixDigits * ci.hi);
  EXPECT_EQ(truth["failures"], json({{"goal not reached", 1}}));

  // crashes are runs, not successes, and a failure kind of their own
  const json& tem = s["models"]["tem"];
  EXPECT_EQ(tem["runs"], 5);
  EXPECT_EQ(tem["successes"], 1);
  EXPECT_EQ(tem["crashes"], 1);
  EXPECT_NEAR(tem["rate"].get<double>(), 0.2, kEps);
  EXPECT_EQ(tem["failures"],
            json({{"missed grasp", 2}, {"collision", 1}, {"crash", 1}}));
  EXPECT_EQ(tem["plan_found"], 2);

  // a failure without a kind is counted as "unknown"
  EXPECT_EQ(s["models"]["initial"]["failures"], json({{"unknown", 1}}));
  EXPECT_EQ(s["models"]["/models/a.json"]["successes"], 1);
}

TEST(Report, SummarizeTimesAndModellingError) {
  const json s = Summarize(Batch());
  // truth planned in 1, 2, 3, 4 s: median (2 + 3) / 2, p90 by linear
  // interpolation at 0.9 * 3 = 2.7 -> 3 + 0.7 * (4 - 3); the values are
  // short decimals, so only the last bit of the arithmetic can differ
  const json& truth = s["models"]["truth"]["planning_seconds"];
  EXPECT_NEAR(truth["median"].get<double>(), 2.5, 4 * kEps);
  EXPECT_NEAR(truth["p90"].get<double>(), 3.7, 4 * 3.7 * kEps);
  EXPECT_NEAR(truth["mean"].get<double>(), 2.5, 4 * kEps);
  EXPECT_EQ(truth["n"], 4);
  // tem: only two runs record a planning time
  const json& tem = s["models"]["tem"]["planning_seconds"];
  EXPECT_EQ(tem["n"], 2);
  EXPECT_NEAR(tem["median"].get<double>(), 15.0, 4 * 15 * kEps);
  // no planning times at all: null, not 0
  EXPECT_TRUE(s["models"]["initial"]["planning_seconds"].is_null());

  // modelling error of successes vs. failures; the crash (0.5 m) is left
  // out and the collision run has no modelling record
  const json& mvs = s["models"]["tem"]["modelling_vs_success"];
  EXPECT_EQ(mvs["success"]["runs"], 1);
  EXPECT_NEAR(mvs["success"]["mean_midpoint_distance"].get<double>(), 0.010,
              kSixDigits * 0.010);
  EXPECT_EQ(mvs["failure"]["runs"], 2);
  EXPECT_NEAR(mvs["failure"]["mean_midpoint_distance"].get<double>(), 0.040,
              kSixDigits * 0.040);
  EXPECT_NEAR(mvs["failure"]["recall"].get<double>(), 0.8, kSixDigits * 0.8);
  // the largest axis offset is the largest of the runs', not their mean
  // (the failures' runs have 0.012 and 0.030 m)
  EXPECT_NEAR(mvs["failure"]["max_axis_offset"].get<double>(), 0.021,
              kSixDigits * 0.021);
  EXPECT_NEAR(mvs["failure"]["largest_axis_offset"].get<double>(), 0.030,
              kSixDigits * 0.030);
  // the true truss is not modelled
  EXPECT_TRUE(s["models"]["truth"]["modelling_vs_success"].is_null());
}

TEST(Report, SummarizePairsOutcomesAndListsReasons) {
  const json s = Summarize(Batch());
  // truth and tem both ran random 0, 1, 2 and ladder 7: they differ on
  // random 1 and 2 (truth succeeded, tem did not); ladder 8 only tem ran
  const json& p = s["paired"]["truth vs tem"];
  EXPECT_EQ(p["models"], json({"truth", "tem"}));
  EXPECT_EQ(p["cases"], 4);
  EXPECT_EQ(p["differ"], 2);
  EXPECT_EQ(p["first_only_success"], 2);
  EXPECT_EQ(p["second_only_success"], 0);
  EXPECT_EQ(s["paired"]["initial vs tem"]["cases"], 1);
  EXPECT_EQ(s["paired"]["initial vs tem"]["second_only_success"], 1);

  // distinct reasons in (scenario, seed) order, each with its run
  EXPECT_EQ(s["failure_examples"]["tem"],
            json({"collision of link3 with m2 (ladder__s7__tem)",
                  "exit code 139 (ladder__s8__tem)",
                  "missed grasp at step 2 (random__s1__tem)"}));
  EXPECT_FALSE(s["failure_examples"].contains("/models/a.json"));
}

TEST(Report, SummarizeIsIndependentOfInputOrder) {
  std::vector<json> results = Batch();
  const std::string expected = Summarize(results).dump(2);
  std::reverse(results.begin(), results.end());
  EXPECT_EQ(Summarize(results).dump(2), expected);
  std::rotate(results.begin(), results.begin() + 4, results.end());
  EXPECT_EQ(Summarize(results).dump(2), expected);
}

TEST(Report, SummarizeLeavesOutWhatARunDidNotRecord) {
  // a run without a plan, an execution or eval's part, and a failure
  // without a failure record
  const json s = Summarize({Result("random", 3, "tem", "success",
                                   {{"modelling", {{"recall", 0.5}}}}),
                            Result("random", 4, "tem", "failure")});
  const json& tem = s["models"]["tem"];
  EXPECT_EQ(tem["runs"], 2);
  EXPECT_EQ(tem["plan_found"], 0);
  EXPECT_TRUE(tem["planning_seconds"].is_null());
  EXPECT_TRUE(tem["real_time_factor_median"].is_null());
  EXPECT_EQ(tem["modelling_vs_success"]["success"]["recall"], 0.5);
  EXPECT_TRUE(tem["modelling_vs_success"]["failure"]["recall"].is_null());
  EXPECT_EQ(tem["failures"], json({{"unknown", 1}}));
}

TEST(Report, SummarizeRejectsBadResults) {
  // the record's reader refuses mistyped fields (RunRecord tests); what is
  // left to the summary: names and duplicates
  EXPECT_EQ(
      ErrorOf({Result("", 3, "tem", "success")}, {"runs/random__s3__tem.json"}),
      "runs/random__s3__tem.json: \"scenario\" is empty; a run result "
      "names its scenario and model source");
  // without sources the message names the index
  EXPECT_TRUE(
      Contains(ErrorOf({Batch()[0], Result("random", 3, "", "success")}),
               "results[1]: \"model_source\" is empty"));

  // a second run of the same case names both files
  EXPECT_EQ(ErrorOf({Result("random", 3, "tem", "success"),
                     Result("random", 3, "tem", "failure")},
                    {"runs/b.json", "runs/a.json"}),
            "runs/a.json and runs/b.json: both are the run of scenario "
            "'random', seed 3, model source 'tem'; keep one of them (or "
            "report them from separate folders)");
  EXPECT_THROW(Summarize(std::vector<json>{}), UsageError);
}

// -------------------------------------------------------- CSV, Markdown --

TEST(Report, CsvHasOneFixedFormatRowPerModel) {
  const std::string csv = SummaryCsv(Summarize(Batch()));
  const Interval truth = Wilson(3, 4);
  const Interval tem = Wilson(1, 5);
  const Interval initial = Wilson(0, 1);
  const Interval a = Wilson(1, 1);
  // ties between failure kinds go to the alphabetically first; an empty
  // cell has its reason in the last column
  const std::string no_planning =
      "\"planning_median_s, planning_p90_s: no run records a planning time\"";
  EXPECT_EQ(
      csv,
      fmt::format(
          "model,runs,successes,rate,ci95_lo,ci95_hi,plan_found,plan_rate,"
          "planning_median_s,planning_p90_s,top_failure,null_reasons\n"
          "truth,4,3,0.7500,{:.4f},{:.4f},4,1.0000,2.500,3.700,goal not "
          "reached,\n"
          "initial,1,0,0.0000,{:.4f},{:.4f},0,0.0000,,,unknown,{}\n"
          "tem,5,1,0.2000,{:.4f},{:.4f},2,0.4000,15.000,19.000,missed grasp,\n"
          "/models/a.json,1,1,1.0000,{:.4f},{:.4f},0,0.0000,,,,{}\n",
          truth.lo, truth.hi, initial.lo, initial.hi, no_planning, tem.lo,
          tem.hi, a.lo, a.hi, no_planning));
  // a model name with a comma is quoted
  const std::string quoted =
      SummaryCsv(Summarize({Result("r", 0, "a,b", "success")}));
  EXPECT_TRUE(Contains(quoted, "\n\"a,b\",1,1,")) << quoted;
}

TEST(Report, MarkdownTablesNameModelsAndReasons) {
  const std::string md = SummaryMarkdown(Summarize(Batch()));
  EXPECT_TRUE(Contains(md,
                       "| model | runs | successes | rate | 95% CI (Wilson) | "
                       "median planning s | main failure reasons |\n"))
      << md;
  EXPECT_TRUE(Contains(md,
                       "| truth | 4 | 3 | 75.0% | [30.1%, 95.4%] | 2.50 | "
                       "goal not reached (1) |\n"))
      << md;
  EXPECT_TRUE(Contains(md, "| missed grasp | 0 | 0 | 2 | 0 |\n")) << md;
  EXPECT_TRUE(Contains(md,
                       "- tem: successes: axis offset 3.0 mm mean, 8.0 mm "
                       "largest; midpoint 10.0 mm, length error 2.00%, recall "
                       "100%, precision 100% (n = 1); failures: "))
      << md;
  EXPECT_TRUE(Contains(md, "- truth vs tem: 4 cases, 2 differ")) << md;
}

// ------------------------------------------------------- zero runs --

// what Summarize says of a model source that the batch asked for and that
// has no valid result
constexpr const char* kNoRuns =
    "no valid run result of this model source, which the batch asked for";

TEST(Report, ASourceWithoutRunsHasNoRateRatherThan0Or100Percent) {
  const json s = Summarize(
      ToRecords({Result("random", 0, "truth", "success", Planned(1.0))}), {},
      {"tem", "truth"});
  EXPECT_EQ(s["model_order"], json({"truth", "tem"}));
  const json& tem = s["models"]["tem"];
  EXPECT_EQ(tem["runs"], 0);
  EXPECT_EQ(tem["successes"], 0);
  for (const char* key : {"rate", "ci95", "plan_rate", "planning_seconds",
                          "modelling_vs_success"}) {
    EXPECT_TRUE(tem[key].is_null()) << key;
    EXPECT_EQ(tem["null_reasons"][key], kNoRuns) << key;
  }
  // the source with a run is unchanged, and has nothing null but what its
  // run did not record
  EXPECT_EQ(s["models"]["truth"]["rate"], 1.0);
  EXPECT_FALSE(s["models"]["truth"]["null_reasons"].contains("rate"));

  // CSV: empty cells, the reason in null_reasons
  EXPECT_TRUE(Contains(SummaryCsv(s),
                       fmt::format("\ntem,0,0,,,,0,,,,,\"rate, ci95_lo, "
                                   "ci95_hi, plan_rate, planning_median_s, "
                                   "planning_p90_s: {}\"\n",
                                   kNoRuns)))
      << SummaryCsv(s);
  // Markdown: a dash and the reason
  const std::string md = SummaryMarkdown(s);
  EXPECT_TRUE(Contains(
      md, fmt::format("| tem | 0 | 0 | — ({}) | — | — | - |\n", kNoRuns)))
      << md;
}

TEST(Report, AGroupOfNoRunsOrNoValuesHasNullMeansWithReasons) {
  // tem: two successes, no failure; one run's model saw no member, so it
  // has no recall; neither has a precision
  const json none_visible = {
      {"recall", nullptr},
      {"null_reasons",
       {{"recall", "no true member is visible in the cloud"},
        {"precision", "the model has no members"}}}};
  const json s = Summarize(
      {Result(
           "random", 0, "tem", "success",
           {{"modelling",
             {{"recall", 0.5},
              {"null_reasons", {{"precision", "the model has no members"}}}}}}),
       Result("random", 1, "tem", "success", {{"modelling", none_visible}})});
  const json& mvs = s["models"]["tem"]["modelling_vs_success"];
  // the recall of the one run that has one, counted as such
  EXPECT_EQ(mvs["success"]["recall"], 0.5);
  EXPECT_EQ(mvs["success"]["measured"]["recall"], 1);
  EXPECT_EQ(mvs["success"]["runs"], 2);
  EXPECT_TRUE(mvs["success"]["precision"].is_null());
  EXPECT_EQ(mvs["success"]["null_reasons"]["precision"],
            "none of the 2 runs has one: the model has no members");
  // no run failed: nothing to average, and that is the reason
  EXPECT_EQ(mvs["failure"]["runs"], 0);
  EXPECT_TRUE(mvs["failure"]["recall"].is_null());
  EXPECT_EQ(mvs["failure"]["null_reasons"]["recall"], "no run failed");
  EXPECT_EQ(mvs["failure"]["null_reasons"]["largest_axis_offset"],
            "no run failed");

  const std::string md = SummaryMarkdown(s);
  EXPECT_TRUE(Contains(md,
                       "recall 50% (1 of 2 runs), precision — (none of "
                       "the 2 runs has one: the model has no members)"))
      << md;
  EXPECT_TRUE(Contains(md, "; failures: — (no run failed)\n")) << md;
}

// ------------------------------------------------------- files, command --

TEST(Report, ReadResultsSkipsPartialFilesAndNamesBadOnes) {
  const fs::path dir = TempDir("read");
  EXPECT_THROW(ReadResults((dir / "missing").string()), UsageError);
  EXPECT_THROW(ReadResults(dir.string()), UsageError);  // no runs/
  fs::create_directories(dir / "runs");
  WriteFile(dir / "runs" / "a.json.tmp", "{");
  WriteFile(dir / "runs" / ".b.json", "{");
  try {
    ReadResults(dir.string());
    ADD_FAILURE() << "no UsageError for a folder without results";
  } catch (const UsageError& e) {
    EXPECT_TRUE(Contains(e.what(), "holds no result file")) << e.what();
  }
  // a folder of bad records only: an error that names the first
  WriteFile(dir / "runs" / "d.json", "{\"scenario\": ");
  try {
    ReadResults(dir.string());
    ADD_FAILURE() << "no UsageError for a folder of truncated JSON";
  } catch (const UsageError& e) {
    EXPECT_TRUE(Contains(e.what(), "none of the 1 files")) << e.what();
    EXPECT_TRUE(Contains(e.what(), (dir / "runs" / "d.json").string()))
        << e.what();
  }
  // a good record among bad ones: read, and the bad ones named
  WriteFile(dir / "runs" / "c.json", RunRecordToJson(ToRecord(Batch()[0])));
  WriteFile(dir / "runs" / "e.json", R"({"outcome": "success"})");
  const ResultFiles files = ReadResults(dir.string());
  ASSERT_EQ(files.results.size(), 1u);
  EXPECT_EQ(files.files[0], (dir / "runs" / "c.json").string());
  ASSERT_EQ(files.skipped.size(), 2u);
  EXPECT_TRUE(Contains(files.skipped[0], (dir / "runs" / "d.json").string() +
                                             ": not a run "
                                             "record"))
      << files.skipped[0];
  EXPECT_TRUE(Contains(files.skipped[1], "schema_version missing"))
      << files.skipped[1];
  fs::remove_all(dir);
}

TEST(Report, RunReportWritesTheSameFilesTwice) {
  const fs::path dir = TempDir("run");
  fs::create_directories(dir / "runs");
  for (const json& r : Batch()) {
    const std::string id = r["run_id"];
    std::string name = id;
    std::replace(name.begin(), name.end(), '/', '_');
    WriteFile(dir / "runs" / (name + ".json"), RunRecordToJson(ToRecord(r)));
  }
  ReportOptions args;
  args.dir = dir.string();
  args.out = (dir / "out").string();
  args.plots = false;
  const ReportOutput report = WriteReport(args);
  const std::string printed = report.markdown;
  const fs::path out = dir / "out";
  const std::string summary = ReadFile(out / "summary.json");
  EXPECT_EQ(json::parse(summary), Summarize(Batch()));
  EXPECT_EQ(ReadFile(out / "summary.csv"), SummaryCsv(Summarize(Batch())));
  EXPECT_EQ(printed, ReadFile(out / "summary.md"));
  EXPECT_FALSE(fs::exists(out / "plots"));
  EXPECT_FALSE(fs::exists(out / "summary.json.tmp"));

  // the same inputs give byte-identical outputs
  WriteReport(args);
  EXPECT_EQ(ReadFile(out / "summary.json"), summary);
  fs::remove_all(dir);
}

TEST(Report, TheSourcesEvalWasAskedForAreReportedWithoutResults) {
  // eval was asked for truth and tem; only truth's result is there (tem's
  // were lost): tem is a source of 0 runs, not a missing row
  const fs::path dir = TempDir("asked");
  fs::create_directories(dir / "runs");
  WriteFile(dir / "runs" / "random__s0__truth.json",
            RunRecordToJson(ToRecord(Batch()[0])));
  WriteFile(dir / "eval.json",
            R"({"args": {"models": "truth,tem"}, "runs_total": 2})");
  ReportOptions args;
  args.dir = dir.string();
  args.plots = false;
  WriteReport(args);
  const json s = json::parse(ReadFile(dir / "summary.json"));
  EXPECT_EQ(s["model_order"], json({"truth", "tem"}));
  EXPECT_EQ(s["models"]["tem"]["runs"], 0);
  EXPECT_EQ(s["models"]["tem"]["null_reasons"]["rate"], kNoRuns);
  // an eval record that cannot be read is named, and the rest reported
  WriteFile(dir / "eval.shard-0-of-2.json", "{");
  const ResultFiles files = ReadResults(dir.string());
  EXPECT_EQ(files.asked_models, (std::vector<std::string>{"tem", "truth"}));
  ASSERT_EQ(files.skipped.size(), 1u);
  EXPECT_TRUE(Contains(files.skipped[0],
                       "eval.shard-0-of-2.json: not an "
                       "eval record"))
      << files.skipped[0];
  fs::remove_all(dir);
}

// the titles of a gnuplot script's plot clauses (title '...')
std::vector<std::string> Titles(const std::string& script) {
  std::vector<std::string> titles;
  for (size_t at = script.find("title '"); at != std::string::npos;
       at = script.find("title '", at + 1)) {
    const size_t end = script.find('\'', at + 7);
    titles.push_back(script.substr(at + 7, end - at - 7));
  }
  return titles;
}

TEST(Report, PlotsHaveAnXAxisTitleAndAKeyEntryPerModelSource) {
  const fs::path dir = TempDir("plots");
  fs::create_directories(dir / "runs");
  for (const json& r : Batch()) {
    std::string name = r["run_id"];
    std::replace(name.begin(), name.end(), '/', '_');
    WriteFile(dir / "runs" / (name + ".json"), RunRecordToJson(ToRecord(r)));
  }
  ReportOptions args;
  args.dir = dir.string();
  const ReportOutput report = WriteReport(args);
  const auto has = [](const std::vector<std::string>& v, const std::string& x) {
    return std::find(v.begin(), v.end(), x) != v.end();
  };
  // each plot's model sources: every source for the success rates; those
  // with a planning time (truth, tem) and a max axis offset (tem) for the
  // others
  const std::map<std::string, std::vector<std::string>> sources = {
      {"success_rates", {"truth", "initial", "tem", "/models/a.json"}},
      {"planning_times", {"truth", "tem"}},
      {"modelling_error_vs_success", {"tem"}}};
  for (const auto& [name, models] : sources) {
    SCOPED_TRACE(name);
    const std::string script = ReadFile(dir / "plots" / (name + ".gp"));
    EXPECT_TRUE(Contains(script, "\nset xlabel '")) << script;
    EXPECT_FALSE(Contains(script, "unset key")) << script;
    const std::vector<std::string> titles = Titles(script);
    for (const std::string& model : models)
      EXPECT_TRUE(has(titles, model)) << model << " has no key entry";
    // a source that is not in the plot has no key entry either
    if (name != "success_rates") {
      EXPECT_FALSE(has(titles, "initial"));
    }
    // gnuplot draws every script that it is given
    if (!FindProgram("gnuplot").empty()) {
      EXPECT_TRUE(has(report.written, "plots/" + name + ".png"))
          << fmt::format("{}", fmt::join(report.written, ", "));
    }
  }
  // the outcomes' symbols have key entries too
  const std::vector<std::string> outcome_titles =
      Titles(ReadFile(dir / "plots" / "modelling_error_vs_success.gp"));
  EXPECT_TRUE(has(outcome_titles, "success"));
  EXPECT_TRUE(has(outcome_titles, "failure"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace climb::scenarios
