#include "scenarios/report.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <tuple>
#include <utility>

#include "models/files.h"
#include "output_text.h"
#include "scenarios/eval.h"
#include "scenarios/process.h"
#include "scenarios/run.h"
#include "scenarios/scenario.h"

namespace climb::scenarios {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// distinct failure reasons listed per model in summary.json
constexpr int kExamplesPerModel = 3;
// failure kinds named in a cell of the Markdown success table
constexpr int kReasonsPerCell = 3;

// ------------------------------------------------------------ numbers --

// x rounded to 6 significant digits, so that summary.json carries no
// floating-point noise (parsed with from_chars: independent of the locale)
double Round(double x) {
  if (!std::isfinite(x)) return x;
  const std::string text = fmt::format("{:.6g}", x);
  double rounded = x;
  std::from_chars(text.data(), text.data() + text.size(), rounded);
  return rounded;
}

// the q-quantile of sorted, non-empty values, interpolating linearly
// between order statistics (numpy's default; q = 0.5 is the median)
double Quantile(const std::vector<double>& sorted, double q) {
  const double h = q * static_cast<double>(sorted.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(h));
  const size_t hi = std::min(lo + 1, sorted.size() - 1);
  return sorted[lo] + (h - static_cast<double>(lo)) * (sorted[hi] - sorted[lo]);
}

// the mean, summed in sorted order so that it does not depend on the input
// order; null for no values
json Mean(std::vector<double> values) {
  if (values.empty()) return nullptr;
  std::sort(values.begin(), values.end());
  double sum = 0;
  for (double v : values) sum += v;
  return Round(sum / static_cast<double>(values.size()));
}

json Median(std::vector<double> values) {
  if (values.empty()) return nullptr;
  std::sort(values.begin(), values.end());
  return Round(Quantile(values, 0.5));
}

// {"n", "median", "p90", "mean", "min", "max"}; null for no values
json Distribution(std::vector<double> values) {
  if (values.empty()) return nullptr;
  std::sort(values.begin(), values.end());
  return {{"n", values.size()},
          {"median", Round(Quantile(values, 0.5))},
          {"p90", Round(Quantile(values, 0.9))},
          {"mean", Mean(values)},
          {"min", Round(values.front())},
          {"max", Round(values.back())}};
}

// ------------------------------------------------------- result fields --

// the planning time of a run: plan.seconds, else timings.plan
std::optional<double> PlanningSeconds(const RunRecord& r) {
  if (r.plan) return r.plan->seconds;
  return r.timings.plan;
}

// the modelling metrics that the summary averages, by name
const std::vector<std::pair<const char*, QualityMetric>>& ModellingMetrics() {
  static const std::vector<std::pair<const char*, QualityMetric>> metrics = {
      {"max_axis_offset", &ModelQuality::max_axis_offset},
      {"mean_axis_offset", &ModelQuality::mean_axis_offset},
      {"mean_midpoint_distance", &ModelQuality::mean_midpoint_distance},
      {"mean_relative_length_error", &ModelQuality::mean_relative_length_error},
      {"mean_axis_angle", &ModelQuality::mean_axis_angle},
      {"recall", &ModelQuality::recall},
      {"precision", &ModelQuality::precision}};
  return metrics;
}

// one validated run result, with the fields the summary groups by
struct Run {
  const RunRecord* result{nullptr};
  std::string source;
  std::string scenario;
  long long seed{0};
  std::string model;
  std::string outcome;
  std::string kind;    // failure kind: "" on success, "crash" for a crash
  std::string reason;  // failure reason: "" on success
};

// "run_id", or the scenario and seed when it has none
std::string RunName(const Run& r) {
  const std::string id = r.result->eval ? r.result->eval->run_id : "";
  return id.empty() ? fmt::format("{} seed {} {}", r.scenario, r.seed, r.model)
                    : id;
}

Run ParseRun(const RunRecord& result, const std::string& source) {
  ValidateResult(result, source);
  Run r;
  r.result = &result;
  r.source = source;
  r.scenario = result.scenario;
  r.seed = static_cast<long long>(result.seed);
  r.model = result.model_source;
  r.outcome = result.outcome;
  if (r.outcome == "success") return r;
  // the reason: failure.reason, else the flat failure_reason
  if (result.failure) r.reason = result.failure->reason;
  if (r.reason.empty()) r.reason = result.failure_reason;
  // a crash counts as its own kind, whatever the runner managed to record
  if (r.outcome == "crash") {
    r.kind = "crash";
  } else {
    r.kind = result.failure ? result.failure->kind : "";
    if (r.kind.empty()) r.kind = "unknown";
  }
  if (r.reason.empty()) r.reason = r.kind;
  return r;
}

// validated runs sorted by (scenario, seed, model); throws on duplicates
std::vector<Run> ParseRuns(const std::vector<RunRecord>& results,
                           const std::vector<std::string>& sources) {
  if (!sources.empty() && sources.size() != results.size()) {
    throw std::invalid_argument(fmt::format(
        "Summarize: {} sources for {} results; expected one per result or "
        "none",
        sources.size(), results.size()));
  }
  std::vector<Run> runs;
  for (size_t i = 0; i < results.size(); ++i) {
    runs.push_back(ParseRun(results[i], i < sources.size()
                                            ? sources[i]
                                            : fmt::format("results[{}]", i)));
  }
  const auto key = [](const Run& r) {
    return std::tie(r.scenario, r.seed, r.model);
  };
  std::sort(runs.begin(), runs.end(), [&](const Run& a, const Run& b) {
    return key(a) != key(b) ? key(a) < key(b) : a.source < b.source;
  });
  for (size_t i = 1; i < runs.size(); ++i) {
    const Run& a = runs[i - 1];
    const Run& b = runs[i];
    if (key(a) == key(b)) {
      throw UsageError(fmt::format(
          "{} and {}: both are the run of scenario '{}', seed {}, model "
          "source '{}'; keep one of them (or report them from separate "
          "folders)",
          a.source, b.source, a.scenario, a.seed, a.model));
    }
  }
  return runs;
}

// the model sources of the runs and the `asked` ones: in ModelSources()'s
// order first, then the others alphabetically
std::vector<std::string> ModelOrder(const std::vector<Run>& runs,
                                    const std::vector<std::string>& asked) {
  const auto rank = [](const std::string& m) {
    const std::vector<std::string>& known = ModelSources();
    return std::find(known.begin(), known.end(), m) - known.begin();
  };
  std::vector<std::string> models = asked;
  for (const Run& r : runs) models.push_back(r.model);
  std::sort(models.begin(), models.end(),
            [&](const std::string& a, const std::string& b) {
              return std::make_pair(rank(a), a) < std::make_pair(rank(b), b);
            });
  models.erase(std::unique(models.begin(), models.end()), models.end());
  return models;
}

// ------------------------------------------------------------ summary --

// `key` of `j` as null, with why in j["null_reasons"][key]
void PutNull(json* j, const std::string& key, const std::string& reason) {
  (*j)[key] = nullptr;
  (*j)["null_reasons"][key] = reason;
}

// The values of a modelling metric over the runs (all with a modelling
// record), and the reason the first run without one gives.
struct MetricValues {
  std::vector<double> values;
  std::string first_null_reason;
};

MetricValues ValuesOf(const std::vector<const Run*>& modelled,
                      const std::string& name, QualityMetric metric) {
  MetricValues v;
  for (const Run* r : modelled) {
    const ModelQuality& q = r->result->modelling->quality;
    if (q.*metric) {
      v.values.push_back(*(q.*metric));
    } else if (v.first_null_reason.empty()) {
      const auto it = q.null_reasons.find(name);
      v.first_null_reason = it != q.null_reasons.end() ? it->second : "";
    }
  }
  return v;
}

// Mean modelling error over the runs of a group that carry a "modelling"
// object: each metric over the runs that have it ("measured" counts them),
// null with a reason when none has (`empty_reason` when the group has no
// modelled run at all).
json ModellingMeans(const std::vector<const Run*>& runs,
                    const std::string& empty_reason) {
  std::vector<const Run*> modelled;
  for (const Run* r : runs) {
    if (r->result->modelling) modelled.push_back(r);
  }
  json means = {{"runs", modelled.size()},
                {"measured", json::object()},
                {"null_reasons", json::object()}};
  const auto put = [&](const std::string& key, const MetricValues& v,
                       const json& value) {
    means["measured"][key] = v.values.size();
    if (!v.values.empty()) {
      means[key] = value;
    } else if (modelled.empty()) {
      PutNull(&means, key, empty_reason);
    } else {
      PutNull(&means, key,
              fmt::format("none of the {} runs has one: {}", modelled.size(),
                          v.first_null_reason));
    }
  };
  for (const auto& [name, metric] : ModellingMetrics()) {
    const MetricValues v = ValuesOf(modelled, name, metric);
    put(name, v, Mean(v.values));
  }
  // the largest axis offset of any run (max_axis_offset above is the mean
  // of each run's largest)
  const MetricValues largest =
      ValuesOf(modelled, "max_axis_offset", &ModelQuality::max_axis_offset);
  put("largest_axis_offset", largest,
      largest.values.empty()
          ? json()
          : json(Round(*std::max_element(largest.values.begin(),
                                         largest.values.end()))));
  return means;
}

// modelling error of successes vs. failures (crashes are left out: the
// runner died, the climb did not fail); null when no run was modelled
json ModellingVsSuccess(const std::vector<const Run*>& runs) {
  std::vector<const Run*> successes;
  std::vector<const Run*> failures;
  bool modelled = false;
  for (const Run* r : runs) {
    modelled |= r->result->modelling.has_value();
    if (r->outcome == "success") successes.push_back(r);
    if (r->outcome == "failure") failures.push_back(r);
  }
  if (!modelled) return nullptr;
  return {{"success",
           ModellingMeans(successes,
                          successes.empty()
                              ? "no run succeeded"
                              : "no successful run records modelling errors")},
          {"failure",
           ModellingMeans(failures,
                          failures.empty()
                              ? "no run failed"
                              : "no failed run records modelling errors")}};
}

// planning times, wall time, speed and modelling error of a model's runs
// into `m`; null with a reason where no run records one (`no_runs` when
// the model has no run)
void AddTimesAndModelling(const std::vector<const Run*>& runs,
                          const std::string& no_runs, json* m) {
  std::vector<double> planning;
  std::vector<double> wall;
  std::vector<double> real_time_factor;
  for (const Run* r : runs) {
    const RunRecord& result = *r->result;
    if (auto seconds = PlanningSeconds(result)) planning.push_back(*seconds);
    if (result.eval) wall.push_back(result.eval->wall_seconds);
    if (result.execution)
      real_time_factor.push_back(result.execution->real_time_factor);
  }
  const auto put = [&](const char* key, const json& value,
                       const char* why_none) {
    if (!value.is_null()) {
      (*m)[key] = value;
    } else {
      PutNull(m, key, runs.empty() ? no_runs : why_none);
    }
  };
  put("planning_seconds", Distribution(planning),
      "no run records a planning time");
  put("wall_seconds_median", Median(wall),
      "no run records eval's wall time (no result written by eval)");
  put("real_time_factor_median", Median(real_time_factor),
      "no run executed a plan");
  put("modelling_vs_success", ModellingVsSuccess(runs),
      "no run records modelling errors (the true truss is not modelled)");
}

// The statistics of one model source's runs. A rate over no run is null
// with `no_runs` as its reason, and so is its interval.
json SummarizeModel(const std::vector<const Run*>& runs,
                    const std::string& no_runs) {
  // outcomes, failure kinds and plans
  int successes = 0;
  int crashes = 0;
  int plan_found = 0;
  json failures = json::object();
  for (const Run* r : runs) {
    plan_found += r->result->plan && r->result->plan->found;
    if (r->outcome == "success") {
      ++successes;
      continue;
    }
    crashes += r->outcome == "crash";
    failures[r->kind] = failures.value(r->kind, 0) + 1;
  }
  const int n = static_cast<int>(runs.size());
  json m = {{"runs", n},
            {"successes", successes},
            {"crashes", crashes},
            {"failures", failures},
            {"plan_found", plan_found},
            {"null_reasons", json::object()}};
  if (const std::optional<Interval> ci = WilsonInterval(successes, n)) {
    m["rate"] = Round(static_cast<double>(successes) / n);
    m["ci95"] = {Round(ci->lo), Round(ci->hi)};
    m["plan_rate"] = Round(static_cast<double>(plan_found) / n);
  } else {
    for (const char* key : {"rate", "ci95", "plan_rate"})
      PutNull(&m, key, no_runs);
  }
  AddTimesAndModelling(runs, no_runs, &m);
  return m;
}

// the first few distinct failure reasons of a model's runs, in run order,
// each with the run it comes from
json FailureExamples(const std::vector<const Run*>& runs) {
  json examples = json::array();
  std::set<std::string> seen;
  for (const Run* r : runs) {
    if (r->outcome == "success" || !seen.insert(r->reason).second) continue;
    if (static_cast<int>(examples.size()) == kExamplesPerModel) break;
    examples.push_back(fmt::format("{} ({})", r->reason, RunName(*r)));
  }
  return examples;
}

// per pair of model sources, the (scenario, seed) cases both ran and how
// their outcomes compare: a failure under a model but not under "truth"
// points at the modelling
json Paired(const std::vector<Run>& runs,
            const std::vector<std::string>& models) {
  std::map<std::pair<std::string, long long>,
           std::map<std::string, std::string>>
      outcomes;
  for (const Run& r : runs) outcomes[{r.scenario, r.seed}][r.model] = r.outcome;
  json paired = json::object();
  for (size_t i = 0; i < models.size(); ++i) {
    for (size_t j = i + 1; j < models.size(); ++j) {
      const std::string& a = models[i];
      const std::string& b = models[j];
      int cases = 0, differ = 0, only_a = 0, only_b = 0;
      for (const auto& [scenario_seed, by_model] : outcomes) {
        const auto ia = by_model.find(a);
        const auto ib = by_model.find(b);
        if (ia == by_model.end() || ib == by_model.end()) continue;
        ++cases;
        differ += ia->second != ib->second;
        only_a += ia->second == "success" && ib->second != "success";
        only_b += ib->second == "success" && ia->second != "success";
      }
      paired[fmt::format("{} vs {}", a, b)] = {{"models", {a, b}},
                                               {"cases", cases},
                                               {"differ", differ},
                                               {"first_only_success", only_a},
                                               {"second_only_success", only_b}};
    }
  }
  return paired;
}

// the sorted distinct versions of each component over all runs
json VersionsSeen(const std::vector<Run>& runs) {
  std::map<std::string, std::set<std::string>> seen;
  for (const Run& r : runs) {
    for (const auto& [name, v] : r.result->versions) seen[name].insert(v);
  }
  json j = json::object();
  for (const auto& [name, values] : seen) j[name] = values;
  return j;
}

// ------------------------------------------------------------ writing --

using internal::CsvField;
using internal::GpString;

// a Markdown table cell: pipes escaped, line breaks flattened
std::string MdCell(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '|') {
      out += "\\|";
    } else {
      out += (c == '\n' || c == '\r') ? ' ' : c;
    }
  }
  return out;
}

// a number in a fixed format, or "" for null
std::string Fixed(const json& v, int decimals) {
  if (!v.is_number()) return "";
  return fmt::format("{:.{}f}", v.get<double>(), decimals);
}

// failure kinds by count (highest first), ties alphabetically
std::vector<std::pair<std::string, int>> KindsByCount(const json& failures) {
  std::vector<std::pair<std::string, int>> kinds;
  for (const auto& [kind, count] : failures.items())
    kinds.emplace_back(kind, count.get<int>());
  std::stable_sort(
      kinds.begin(), kinds.end(),
      [](const auto& a, const auto& b) { return a.second > b.second; });
  return kinds;
}

// ------------------------------------------------------------- plots --

// a string column of a gnuplot data file (double quotes are not escapable)
std::string DatString(const std::string& s) {
  std::string out = "\"";
  for (char c : s) out += (c == '"' || c == '\n') ? '\'' : c;
  return out + "\"";
}

// the lines every script starts with; `outfile` can be set on the command
// line (gnuplot -e "outfile='x.png'" name.gp) and defaults to name.png
std::string GpHeader(const std::string& name, const std::string& what) {
  return fmt::format(
      "# climbsim report: {}\n"
      "# data: {}.dat; render with: gnuplot {}.gp\n"
      "if (!exists(\"outfile\")) outfile = '{}.png'\n"
      "set terminal pngcairo size 960,540 noenhanced font 'sans,11'\n"
      "set output outfile\n"
      "set grid ytics\n",
      what, name, name, name);
}

// one figure: its data file and gnuplot script (empty: nothing to draw)
struct Plot {
  std::string name;
  std::string data;
  std::string script;
  std::string why_empty;  // reason it is skipped, when script is empty
};

// The colour of a model source in every plot: the model figures' colours
// for truth, initial and tem, a fixed palette for the others (by their
// place in the model order).
std::string ModelColor(const std::string& model, size_t index) {
  if (model == "truth") return "#444444";
  if (model == "initial") return "#e08030";
  if (model == "tem") return "#3070c0";
  static const char* const kOthers[] = {"#30a050", "#9050b0", "#c04080",
                                        "#50a0a0", "#a08030", "#606090"};
  return kOthers[index % (sizeof kOthers / sizeof kOthers[0])];
}

// the model order of a summary, as strings
std::vector<std::string> ModelNames(const json& summary) {
  std::vector<std::string> models;
  for (const json& m : summary["model_order"])
    models.push_back(m.get<std::string>());
  return models;
}

// Success rate per model with its Wilson interval, as bars: one bar clause
// per model (its colour and key entry), the intervals and the counts. A
// model of no run has NaN there (no bar) and the label "no runs".
Plot SuccessRatesPlot(const json& summary) {
  Plot p{"success_rates", "", "", ""};
  p.data =
      "# x, model, success rate %, 95% Wilson lo %, hi %, label height %, "
      "label (successes/runs); NaN: no run\n";
  const std::vector<std::string> models = ModelNames(summary);
  std::string bars;
  for (size_t i = 0; i < models.size(); ++i) {
    const json& m = summary["models"][models[i]];
    const bool any = m["rate"].is_number();
    const auto pct = [&](const json& v) {
      return any ? fmt::format("{:.3f}", 100 * v.get<double>())
                 : std::string("NaN");
    };
    p.data += fmt::format(
        "{} {} {} {} {} {:.3f} {}\n", i, DatString(models[i]), pct(m["rate"]),
        any ? pct(m["ci95"][0]) : "NaN", any ? pct(m["ci95"][1]) : "NaN",
        any ? 100 * m["ci95"][1].get<double>() + 2 : 4.0,
        DatString(any ? fmt::format("{}/{}", m["successes"].get<int>(),
                                    m["runs"].get<int>())
                      : "no runs"));
    bars += fmt::format(
        "{}every ::{}::{} using 1:3:xtic(2) with boxes lc rgb '{}' title {}, "
        "\\\n     ",
        i == 0 ? "'success_rates.dat' " : "'' ", i, i, ModelColor(models[i], i),
        GpString(any ? models[i] : models[i] + " (no runs)"));
  }
  p.script = GpHeader(p.name, "success rate per model source") +
             fmt::format(
                 "set title 'Success rate per model source (bars: 95% Wilson "
                 "interval)'\n"
                 "set xlabel 'model source'\n"
                 "set ylabel 'success rate (%)'\n"
                 "set yrange [0:110]\n"
                 "set xrange [-0.6:{:.1f}]\n"
                 "set style fill solid 0.8 border -1\n"
                 "set boxwidth 0.6\n"
                 "set key outside right top\n"
                 "plot {}'' using 1:3:4:5 with yerrorbars lc rgb '#000000' "
                 "pt -1 lw 1.5 title '95% Wilson interval', \\\n"
                 "     '' using 1:6:7 with labels notitle\n",
                 static_cast<double>(models.size()) - 0.4, bars);
  return p;
}

// planning times per model as empirical CDFs (one data block per model)
Plot PlanningTimesPlot(const std::vector<Run>& runs,
                       const std::vector<std::string>& models) {
  Plot p{"planning_times", "", "", ""};
  std::string plots;
  int block = 0;
  for (size_t m = 0; m < models.size(); ++m) {
    const std::string& model = models[m];
    std::vector<double> seconds;
    for (const Run& r : runs) {
      if (r.model != model) continue;
      if (auto s = PlanningSeconds(*r.result)) seconds.push_back(*s);
    }
    if (seconds.empty()) continue;
    std::sort(seconds.begin(), seconds.end());
    // block `block`: the step function starts at 0 below the fastest run
    p.data += fmt::format(
        "# block {}: model {}, {} runs with a planning time; columns: "
        "planning seconds, fraction of those runs planned within it\n",
        block, DatString(model), seconds.size());
    p.data += fmt::format("{:.6g} 0\n", seconds.front());
    for (size_t i = 0; i < seconds.size(); ++i) {
      p.data += fmt::format("{:.6g} {:.6g}\n", seconds[i],
                            static_cast<double>(i + 1) / seconds.size());
    }
    p.data += "\n\n";
    plots += fmt::format(
        "{}'planning_times.dat' index {} using 1:2 with steps "
        "lw 2 lc rgb '{}' title {}",
        block == 0 ? "plot " : ", \\\n     ", block, ModelColor(model, m),
        GpString(model));
    ++block;
  }
  if (block == 0) {
    p.why_empty = "no run records a planning time";
    return p;
  }
  p.script = GpHeader(p.name, "planning time per model source (CDF)") +
             "set title 'Planning time per model source (empirical CDF)'\n"
             "set xlabel 'planning time (s)'\n"
             "set ylabel 'fraction of runs'\n"
             "set yrange [0:1.05]\n"
             "set key bottom right\n" +
             plots + "\n";
  return p;
}

// the points of one (model, outcome) column of the modelling error plot
// at x = group, spread sideways by a deterministic jitter; `count` is set
// to how many runs it holds
std::string OutcomePoints(const std::vector<Run>& runs,
                          const std::string& model, const char* outcome,
                          int group, int* count) {
  std::string points;
  int k = 0;
  for (const Run& r : runs) {
    if (r.model != model || r.outcome != outcome) continue;
    if (!r.result->modelling) continue;
    const std::optional<double>& d =
        r.result->modelling->quality.max_axis_offset;
    if (!d) continue;  // no member matched: no offset to draw
    // golden-ratio sequence: evenly spread, the same on every run
    const double jitter = 0.5 * (std::fmod(k * 0.6180339887, 1.0) - 0.5);
    points += fmt::format("{:.4f} {:.6g} {}\n", group + jitter, 1e3 * *d,
                          DatString(RunName(r)));
    ++k;
  }
  *count = k;
  return points;
}

// The largest axis offset of the model (mm: how far a grasp planned on it
// lands from a true axis; the capture tolerance is 10 mm) vs. outcome: one
// column of points per (model, outcome), coloured by model and shaped by
// outcome; the key has an entry (keyentry) per model colour, as a square,
// and per outcome shape, in black.
Plot ModellingErrorPlot(const std::vector<Run>& runs,
                        const std::vector<std::string>& models) {
  Plot p{"modelling_error_vs_success", "", "", ""};
  const std::map<std::string, int> shapes = {
      {"success", 7}, {"failure", 2}, {"crash", 6}};
  std::string plots;
  std::string xtics;
  std::string keys;
  std::set<std::string> outcomes;
  int group = 0;
  for (size_t m = 0; m < models.size(); ++m) {
    bool keyed = false;
    for (const char* outcome : {"success", "failure", "crash"}) {
      int k = 0;
      const std::string points =
          OutcomePoints(runs, models[m], outcome, group, &k);
      if (k == 0) continue;
      p.data += fmt::format(
          "# block {}: {} runs of model {} with outcome {}; x (jittered), "
          "max axis offset mm, run\n{}\n\n",
          group, k, DatString(models[m]), outcome, points);
      xtics += fmt::format("{}{} {}", group == 0 ? "" : ", ",
                           GpString(fmt::format("{} {}", models[m], outcome)),
                           group);
      plots += fmt::format(
          "{}'modelling_error_vs_success.dat' index {} using 1:2 with points "
          "pt {} ps 1.2 lc rgb '{}' notitle",
          group == 0 ? "plot " : ", \\\n     ", group, shapes.at(outcome),
          ModelColor(models[m], m));
      if (!keyed) {
        keys += fmt::format(
            ", \\\n     keyentry with points pt 5 ps 1.2 lc rgb '{}' title {}",
            ModelColor(models[m], m), GpString(models[m]));
      }
      keyed = true;
      outcomes.insert(outcome);
      ++group;
    }
  }
  if (group == 0) {
    p.why_empty = "no run records modelling.max_axis_offset";
    return p;
  }
  plots += keys;
  for (const char* outcome : {"success", "failure", "crash"}) {
    if (!outcomes.count(outcome)) continue;
    plots += fmt::format(
        ", \\\n     keyentry with points pt {} ps 1.2 lc rgb '#000000' "
        "title '{}'",
        shapes.at(outcome), outcome);
  }
  p.script = GpHeader(p.name, "modelling error vs. run outcome") +
             "set title 'Largest axis offset of the model vs. outcome'\n"
             "set xlabel 'model source and outcome'\n"
             "set ylabel 'max axis offset (mm)'\n"
             "set yrange [0:*]\n"
             "set key outside right top\n" +
             fmt::format("set xrange [-0.6:{:.1f}]\n", group - 0.4) +
             "set xtics (" + xtics + ")\n" + plots + "\n";
  return p;
}

// removes `path` when it exists (a missing file is no error)
void RemoveIfThere(const fs::path& path) {
  std::error_code ec;
  fs::remove(path, ec);
}

// writes the plot's .dat and .gp and, with `render`, draws its PNG through
// a temporary name; returns what it wrote (empty: a warning went to stderr)
std::string WritePlot(const fs::path& dir, const Plot& p, bool render) {
  const fs::path png = dir / (p.name + ".png");
  if (p.script.empty()) {
    // a figure of an earlier report would no longer match the summary
    for (const char* ext : {".png", ".dat", ".gp"})
      RemoveIfThere(dir / (p.name + ext));
    fmt::print(stderr, "report: skipped plots/{}.png: {}\n", p.name,
               p.why_empty);
    return "";
  }
  models::WriteFileAtomically(dir / (p.name + ".dat"), p.data);
  models::WriteFileAtomically(dir / (p.name + ".gp"), p.script);
  if (!render) {
    RemoveIfThere(png);
    return fmt::format("plots/{}.gp", p.name);
  }
  const std::string tmp = p.name + ".png.tmp";
  ProcessSpec gnuplot;
  gnuplot.argv = {"gnuplot", "-e", fmt::format("outfile='{}'", tmp),
                  p.name + ".gp"};
  gnuplot.working_dir = dir;
  if (!Succeeded(RunProcess(gnuplot)) || !fs::exists(dir / tmp)) {
    RemoveIfThere(dir / tmp);
    RemoveIfThere(png);
    fmt::print(stderr,
               "report: warning: gnuplot failed on plots/{}.gp (run it in {} "
               "to see why)\n",
               p.name, dir.string());
    return "";
  }
  fs::rename(dir / tmp, png);
  return fmt::format("plots/{}.png", p.name);
}

// the three figures in out/plots; returns the files written
std::vector<std::string> WritePlots(const fs::path& out, const json& summary,
                                    const std::vector<Run>& runs) {
  const fs::path dir = out / "plots";
  fs::create_directories(dir);
  const bool render = !FindProgram("gnuplot").empty();
  if (!render) {
    fmt::print(stderr,
               "report: warning: gnuplot not found (Debian package "
               "gnuplot-nox); wrote the plots' .dat and .gp files only\n");
  }
  const std::vector<std::string> models = ModelNames(summary);
  std::vector<std::string> written;
  for (const Plot& p :
       {SuccessRatesPlot(summary), PlanningTimesPlot(runs, models),
        ModellingErrorPlot(runs, models)}) {
    const std::string file = WritePlot(dir, p, render);
    if (!file.empty()) written.push_back(file);
  }
  return written;
}

// The model sources of dir/eval.json and dir/eval.shard-*-of-*.json
// (args.models, as eval wrote it), sorted and distinct; a file that cannot
// be read is named in `skipped`.
std::vector<std::string> AskedModels(const std::string& dir,
                                     std::vector<std::string>* skipped) {
  std::set<std::string> models;
  for (const fs::directory_entry& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (!e.is_regular_file() || name.rfind("eval", 0) != 0 ||
        e.path().extension() != ".json") {
      continue;
    }
    try {
      std::ifstream in(e.path(), std::ios::binary);
      const json record = json::parse(in);
      for (const std::string& m :
           ParseModels(record.at("args").at("models").get<std::string>()))
        models.insert(m);
    } catch (const std::exception& error) {
      skipped->push_back(fmt::format(
          "{}: not an eval record, so its model sources are not reported "
          "({})",
          e.path().string(), error.what()));
    }
  }
  return {models.begin(), models.end()};
}

// a writable output folder (created when missing)
fs::path OutputDir(const ReportOptions& args) {
  const fs::path out(args.out.empty() ? args.dir : args.out);
  std::error_code ec;
  if (fs::exists(out, ec) && !fs::is_directory(out, ec)) {
    throw UsageError(fmt::format(
        "--out {}: exists and is not a folder; choose a folder", out.string()));
  }
  fs::create_directories(out, ec);
  if (ec) {
    throw UsageError(fmt::format("--out {}: cannot create the folder: {}",
                                 out.string(), ec.message()));
  }
  return out;
}

}  // namespace

// ---------------------------------------------------------- statistics --

std::optional<Interval> WilsonInterval(int successes, int runs, double z) {
  if (runs < 0 || successes < 0 || successes > runs) {
    throw std::invalid_argument(fmt::format(
        "WilsonInterval: successes = {}, runs = {}: expected 0 <= successes "
        "<= runs",
        successes, runs));
  }
  if (!(z > 0 && std::isfinite(z))) {
    throw std::invalid_argument(
        fmt::format("WilsonInterval: z = {}: expected a finite z > 0", z));
  }
  if (runs == 0) return std::nullopt;  // no trial: nothing is known
  // the score interval: centre and half-width shrunk towards 1/2
  const double n = runs;
  const double p = successes / n;
  const double z2 = z * z;
  const double denominator = 1 + z2 / n;
  const double centre = (p + z2 / (2 * n)) / denominator;
  const double half =
      z / denominator * std::sqrt(p * (1 - p) / n + z2 / (4 * n * n));
  Interval ci{std::max(0.0, centre - half), std::min(1.0, centre + half)};
  // at the ends the bound is exact; rounding must not move it
  if (successes == 0) ci.lo = 0;
  if (successes == runs) ci.hi = 1;
  return ci;
}

// -------------------------------------------------------------- input --

void ValidateResult(const RunRecord& result, const std::string& source) {
  for (const auto& [key, value] : {std::pair<const char*, const std::string*>{
                                       "scenario", &result.scenario},
                                   {"model_source", &result.model_source}}) {
    if (value->empty()) {
      throw UsageError(fmt::format(
          "{}: \"{}\" is empty; a run result names its scenario and model "
          "source",
          source, key));
    }
  }
  if (result.seed >
      static_cast<std::uint64_t>(std::numeric_limits<long long>::max())) {
    throw UsageError(
        fmt::format("{}: \"seed\" {} is out of range", source, result.seed));
  }
}

ResultFiles ReadResults(const std::string& dir) {
  if (!fs::is_directory(dir)) {
    throw UsageError(
        fmt::format("report {}: not a folder; expected a batch folder holding "
                    "runs/*.json",
                    dir));
  }
  const fs::path runs = fs::path(dir) / "runs";
  if (!fs::is_directory(runs)) {
    throw UsageError(fmt::format(
        "report {}: no runs/ folder in it; expected {}/*.json, one result "
        "file per run",
        dir, runs.string()));
  }
  // result files, sorted by name; dot files and runs being written skipped
  std::vector<fs::path> paths;
  for (const fs::directory_entry& e : fs::directory_iterator(runs)) {
    const std::string name = e.path().filename().string();
    if (!e.is_regular_file() || name.front() == '.' ||
        e.path().extension() != ".json") {
      continue;
    }
    paths.push_back(e.path());
  }
  std::sort(paths.begin(), paths.end());
  if (paths.empty()) {
    throw UsageError(fmt::format(
        "report {}: {} holds no result file (*.json); run the batch first", dir,
        runs.string()));
  }
  // a file that is not a valid record is named and left out
  ResultFiles files;
  for (const fs::path& path : paths) {
    try {
      files.results.push_back(ReadRunRecord(path.string()));
      files.files.push_back(path.string());
    } catch (const RunRecordError& e) {
      files.skipped.push_back(e.what());
    }
  }
  if (files.results.empty()) {
    throw UsageError(fmt::format(
        "report {}: none of the {} files in {} is a valid run record (the "
        "first: {}); rerun them with eval --resume",
        dir, paths.size(), runs.string(), files.skipped.front()));
  }
  files.asked_models = AskedModels(dir, &files.skipped);
  return files;
}

// ------------------------------------------------------------ summary --

json Summarize(const std::vector<RunRecord>& results,
               const std::vector<std::string>& sources,
               const std::vector<std::string>& asked_models) {
  if (results.empty()) {
    throw UsageError("Summarize: no run results to summarize");
  }
  const std::vector<Run> runs = ParseRuns(results, sources);
  const std::vector<std::string> models = ModelOrder(runs, asked_models);

  // per model source: its statistics and a few failure reasons
  json per_model = json::object();
  json examples = json::object();
  for (const std::string& model : models) {
    std::vector<const Run*> mine;
    for (const Run& r : runs) {
      if (r.model == model) mine.push_back(&r);
    }
    per_model[model] = SummarizeModel(
        mine,
        "no valid run result of this model source, which the batch asked "
        "for");
    json e = FailureExamples(mine);
    if (!e.empty()) examples[model] = e;
  }

  // what the batch covers
  std::set<std::string> scenarios;
  long long seed_min = runs.front().seed;
  long long seed_max = runs.front().seed;
  for (const Run& r : runs) {
    scenarios.insert(r.scenario);
    seed_min = std::min(seed_min, r.seed);
    seed_max = std::max(seed_max, r.seed);
  }
  return {{"model_order", models},
          {"models", per_model},
          {"runs", runs.size()},
          {"scenarios", scenarios},
          {"seeds", {seed_min, seed_max}},
          {"failure_examples", examples},
          {"paired", Paired(runs, models)},
          {"versions", VersionsSeen(runs)}};
}

std::string SummaryCsv(const json& summary) {
  std::string csv =
      "model,runs,successes,rate,ci95_lo,ci95_hi,plan_found,plan_rate,"
      "planning_median_s,planning_p90_s,top_failure,null_reasons\n";
  for (const json& name : summary["model_order"]) {
    const json& m = summary["models"][name.get<std::string>()];
    // a number's cell, or an empty one whose reason is the summary's for
    // `key` (cells in column order, so that null_reasons is too)
    std::vector<std::pair<std::string, std::string>> empty;
    const auto cell = [&](const char* column, const char* key, const json& v,
                          int decimals) {
      if (v.is_number()) return Fixed(v, decimals);
      empty.emplace_back(column, m["null_reasons"].value(key, "no value"));
      return std::string();
    };
    const json none;
    const json& ci =
        m["ci95"].is_array() ? m["ci95"] : json::array({none, none});
    const json& planning = m["planning_seconds"];
    const std::string rate = cell("rate", "rate", m["rate"], 4);
    const std::string lo = cell("ci95_lo", "ci95", ci[0], 4);
    const std::string hi = cell("ci95_hi", "ci95", ci[1], 4);
    const std::string plan_rate =
        cell("plan_rate", "plan_rate", m["plan_rate"], 4);
    const std::string median =
        cell("planning_median_s", "planning_seconds",
             planning.is_null() ? none : planning["median"], 3);
    const std::string p90 =
        cell("planning_p90_s", "planning_seconds",
             planning.is_null() ? none : planning["p90"], 3);
    const auto kinds = KindsByCount(m["failures"]);
    csv += fmt::format("{},{},{},{},{},{},{},{},{},{},{},{}\n",
                       CsvField(name.get<std::string>()), m["runs"].get<int>(),
                       m["successes"].get<int>(), rate, lo, hi,
                       m["plan_found"].get<int>(), plan_rate, median, p90,
                       kinds.empty() ? "" : CsvField(kinds.front().first),
                       internal::NullReasonsField(empty));
  }
  return csv;
}

namespace {

// "axis offset 3.1 mm mean, 8.0 mm largest; midpoint 12.0 mm, length error
// 2.10%, recall 100%, precision 100% (n = 4)" for one group of runs: a
// metric without a value is "—" and its reason, a metric that only some of
// the runs have says how many
std::string ModellingText(const json& group) {
  const int n = group["runs"].get<int>();
  const json& reasons = group["null_reasons"];
  if (n == 0) return fmt::format("— ({})", reasons.value("recall", "no runs"));
  const auto metric = [&](const char* key, double k, int decimals,
                          const char* unit) {
    const json& v = group[key];
    if (!v.is_number())
      return fmt::format("— ({})", reasons.value(key, "no value"));
    std::string text =
        fmt::format("{:.{}f}{}", k * v.get<double>(), decimals, unit);
    const int measured = group["measured"].value(key, n);
    if (measured < n) text += fmt::format(" ({} of {} runs)", measured, n);
    return text;
  };
  return fmt::format(
      "axis offset {} mean, {} largest; midpoint {}, length error {}, recall "
      "{}, precision {} (n = {})",
      metric("mean_axis_offset", 1e3, 1, " mm"),
      metric("largest_axis_offset", 1e3, 1, " mm"),
      metric("mean_midpoint_distance", 1e3, 1, " mm"),
      metric("mean_relative_length_error", 100, 2, "%"),
      metric("recall", 100, 0, "%"), metric("precision", 100, 0, "%"), n);
}

}  // namespace

// summary.md's table of success rates per model
std::string SuccessTable(const json& summary) {
  const json& order = summary["model_order"];
  std::string md;
  md +=
      "| model | runs | successes | rate | 95% CI (Wilson) | median planning "
      "s | main failure reasons |\n"
      "|---|---:|---:|---:|---|---:|---|\n";
  for (const json& name : order) {
    const json& m = summary["models"][name.get<std::string>()];
    std::vector<std::string> reasons;
    for (const auto& [kind, count] : KindsByCount(m["failures"])) {
      if (static_cast<int>(reasons.size()) == kReasonsPerCell) break;
      reasons.push_back(fmt::format("{} ({})", kind, count));
    }
    // a rate over no run is "—" and why, not 0% or 100%
    const json& planning = m["planning_seconds"];
    const std::string rate =
        m["rate"].is_number()
            ? fmt::format("{:.1f}%", 100 * m["rate"].get<double>())
            : fmt::format("— ({})",
                          m["null_reasons"].value("rate", "no value"));
    const std::string ci = m["ci95"].is_array()
                               ? fmt::format("[{:.1f}%, {:.1f}%]",
                                             100 * m["ci95"][0].get<double>(),
                                             100 * m["ci95"][1].get<double>())
                               : "—";
    md += fmt::format(
        "| {} | {} | {} | {} | {} | {} | {} |\n",
        MdCell(name.get<std::string>()), m["runs"].get<int>(),
        m["successes"].get<int>(), MdCell(rate), ci,
        planning.is_null() ? "—" : Fixed(planning["median"], 2),
        reasons.empty() ? "-"
                        : MdCell(fmt::format("{}", fmt::join(reasons, ", "))));
  }

  return md;
}

// summary.md's failure kinds per model, the most frequent overall first
std::string FailureKindsTable(const json& summary) {
  const json& order = summary["model_order"];
  std::string md;
  json totals = json::object();
  for (const json& name : order) {
    for (const auto& [kind, count] :
         summary["models"][name.get<std::string>()]["failures"].items())
      totals[kind] = totals.value(kind, 0) + count.get<int>();
  }
  if (!totals.empty()) {
    md += "\n## Failure kinds\n\n| kind |";
    std::string rule = "|---|";
    for (const json& name : order) {
      md += fmt::format(" {} |", MdCell(name.get<std::string>()));
      rule += "---:|";
    }
    md += "\n" + rule + "\n";
    for (const auto& [kind, total] : KindsByCount(totals)) {
      md += fmt::format("| {} |", MdCell(kind));
      for (const json& name : order) {
        const json& f = summary["models"][name.get<std::string>()]["failures"];
        md += fmt::format(" {} |", f.value(kind, 0));
      }
      md += "\n";
    }
  }

  return md;
}

// summary.md's modelling error of successes vs. failures
std::string ModellingSection(const json& summary) {
  const json& order = summary["model_order"];
  std::string md;
  md += "\n## Modelling error vs. outcome\n\n";
  bool any = false;
  for (const json& name : order) {
    const json& mvs =
        summary["models"][name.get<std::string>()]["modelling_vs_success"];
    if (mvs.is_null()) continue;
    any = true;
    md += fmt::format(
        "- {}: successes: {}; failures: {}\n", MdCell(name.get<std::string>()),
        ModellingText(mvs["success"]), ModellingText(mvs["failure"]));
  }
  if (!any) md += "No run records modelling errors.\n";

  return md;
}

// summary.md's paired outcomes: which model's failures the others do not
// share
std::string PairedSection(const json& summary) {
  const json& order = summary["model_order"];
  std::string md;
  if (!summary["paired"].empty()) {
    md += "\n## Paired outcomes (same scenario and seed)\n\n";
    for (size_t i = 0; i < order.size(); ++i) {
      for (size_t j = i + 1; j < order.size(); ++j) {
        const std::string a = order[i].get<std::string>();
        const std::string b = order[j].get<std::string>();
        const json& p = summary["paired"][fmt::format("{} vs {}", a, b)];
        md += fmt::format(
            "- {} vs {}: {} cases, {} differ (only {} succeeded: {}; only {} "
            "succeeded: {})\n",
            MdCell(a), MdCell(b), p["cases"].get<int>(), p["differ"].get<int>(),
            MdCell(a), p["first_only_success"].get<int>(), MdCell(b),
            p["second_only_success"].get<int>());
      }
    }
  }
  return md;
}

std::string SummaryMarkdown(const json& summary) {
  const json& seeds = summary["seeds"];
  std::vector<std::string> scenarios;
  for (const json& s : summary["scenarios"])
    scenarios.push_back(s.get<std::string>());
  std::string md = fmt::format(
      "# climbsim report\n\n{} runs; scenarios: {}; seeds {} to {}.\n\n",
      summary["runs"].get<int>(),
      MdCell(fmt::format("{}", fmt::join(scenarios, ", "))),
      seeds[0].get<long long>(), seeds[1].get<long long>());
  return md + SuccessTable(summary) + FailureKindsTable(summary) +
         ModellingSection(summary) + PairedSection(summary);
}

// ------------------------------------------------------------- report --

ReportOutput WriteReport(const ReportOptions& args) {
  const ResultFiles files = ReadResults(args.dir);
  const json summary =
      Summarize(files.results, files.files, files.asked_models);
  const fs::path out = OutputDir(args);

  ReportOutput report;
  report.markdown = SummaryMarkdown(summary);
  report.runs = summary["runs"].get<int>();
  report.skipped = files.skipped;
  report.dir = out.string();
  models::WriteFileAtomically(out / "summary.json", summary.dump(2) + "\n");
  models::WriteFileAtomically(out / "summary.csv", SummaryCsv(summary));
  models::WriteFileAtomically(out / "summary.md", report.markdown);
  report.written = {"summary.json", "summary.csv", "summary.md"};
  if (args.plots) {
    // the runs again, for the per-run figures (already validated)
    const std::vector<Run> runs = ParseRuns(files.results, files.files);
    for (const std::string& f : WritePlots(out, summary, runs))
      report.written.push_back(f);
  }
  return report;
}

}  // namespace climb::scenarios
