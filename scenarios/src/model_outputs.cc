#include <fmt/format.h>
#include <fmt/ranges.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <optional>
#include <utility>

#include "models/files.h"
#include "output_text.h"
#include "scenarios/process.h"
#include "scenarios/stages.h"

namespace climb::scenarios {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

json Vec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

json MappingJson(const tem::MappingOptions& m) {
  return {{"leaf", m.leaf},
          {"min_range", m.min_range},
          {"max_range", m.max_range},
          {"outlier_neighbours", m.outlier_neighbours},
          {"outlier_stddev", m.outlier_stddev},
          {"outlier_range_aware", m.outlier_range_aware},
          {"fusion", tem::ToString(m.fusion)},
          {"tsdf_truncation", m.tsdf_truncation},
          {"poses", tem::ToString(m.poses)},
          {"drift",
           {{"translation_per_metre", m.drift.translation_per_metre},
            {"rotation_per_metre", m.drift.rotation_per_metre},
            {"rotation_per_radian", m.drift.rotation_per_radian}}},
          {"seed", m.seed},
          {"icp", m.icp},
          {"icp_max_distance", m.icp_max_distance},
          {"icp_iterations", m.icp_iterations},
          {"icp_leaf", m.icp_leaf},
          {"odometry_window", m.odometry_window},
          {"odometry_depth_diff", m.odometry_depth_diff},
          {"keyframe_interval", m.keyframe_interval},
          {"loop_distance", m.loop_distance},
          {"loop_angle", m.loop_angle},
          {"refinement_rounds", m.refinement_rounds},
          {"refinement_leaf", m.refinement_leaf},
          {"refinement_distance", m.refinement_distance}};
}

json InitialJson(const tem::InitialOptions& i) {
  return {{"leaf", i.leaf},
          {"run_bin", i.run_bin},
          {"run_density", i.run_density},
          {"plane_threshold", i.plane_threshold},
          {"plane_min_fill", i.plane_min_fill},
          {"plane_iterations", i.plane_iterations},
          {"plane_min_share", i.plane_min_share},
          {"max_planes", i.max_planes},
          {"smoothing_radius", i.smoothing_radius},
          {"normal_neighbours", i.normal_neighbours},
          {"cylinder_threshold", i.cylinder_threshold},
          {"cylinder_normal_weight", i.cylinder_normal_weight},
          {"cylinder_iterations", i.cylinder_iterations},
          {"cylinder_final_iterations", i.cylinder_final_iterations},
          {"cylinder_cluster_tolerance", i.cylinder_cluster_tolerance},
          {"cylinder_shape_fits", i.cylinder_shape_fits},
          {"radius_min", i.radius_min},
          {"radius_max", i.radius_max},
          {"min_cylinder_points", i.min_cylinder_points},
          {"max_cylinders", i.max_cylinders},
          {"max_rejected", i.max_rejected},
          {"run_gap", i.run_gap},
          {"min_run_length", i.min_run_length},
          {"min_run_points", i.min_run_points}};
}

json TemJson(const tem::TemOptions& t) {
  return {{"lambda", t.lambda},
          {"epsilon", t.epsilon},
          {"min_gap", t.min_gap},
          {"repeat_gap_rule", t.repeat_gap_rule},
          {"box_margin", t.box_margin},
          {"surface_tolerance", t.surface_tolerance},
          {"density_bin", t.density_bin},
          {"normal_tolerance", t.normal_tolerance},
          {"min_density", t.min_density},
          {"max_slides", t.max_slides},
          {"merge_distance", t.merge_distance},
          {"merge_gap", t.merge_gap},
          {"bridge_gap", t.bridge_gap},
          {"bridge_margin", t.bridge_margin},
          {"joint_reach", t.joint_reach},
          {"split_distance", t.split_distance},
          {"drop_doubled", t.drop_doubled}};
}

json EvaluationJson(const tem::EvaluationOptions& e) {
  return {{"max_angle", e.max_angle},
          {"max_distance", e.max_distance},
          {"min_coverage", e.min_coverage},
          {"visible_distance", e.visible_distance},
          {"min_visible_points", e.min_visible_points},
          {"visible_end_margin", e.visible_end_margin}};
}

json ParametersJson(const scenarios::ModellingConfig& c) {
  return {{"mapping", MappingJson(c.mapping)},
          {"initial", InitialJson(c.initial)},
          {"tem", TemJson(c.tem)},
          {"evaluation", EvaluationJson(c.evaluation)}};
}

// `value` under `key`, or null there and `reason` under null_reasons[key]
void PutMetric(json* j, const std::string& key,
               const std::optional<double>& value, const std::string& reason) {
  if (value) {
    (*j)[key] = *value;
  } else {
    (*j)[key] = nullptr;
    (*j)["null_reasons"][key] = reason;
  }
}

// one true member's errors (null, with the reason, when nothing matched it)
json MemberJson(const tem::MemberError& e) {
  json m = {{"true_id", e.true_id},
            {"visible", e.visible},
            {"matched", e.matched},
            {"true_length", e.true_length},
            {"null_reasons", json::object()}};
  const auto put = [&](const char* key, double tem::MatchErrors::*field,
                       double scale) {
    const std::optional<double> v =
        e.errors ? std::optional<double>(scale * ((*e.errors).*field))
                 : std::nullopt;
    PutMetric(&m, key, v, e.errors_null_reason);
  };
  put("model_length", &tem::MatchErrors::model_length, 1);
  put("length_error", &tem::MatchErrors::length_error, 1);
  put("relative_length_error", &tem::MatchErrors::relative_length_error, 1);
  put("midpoint_distance", &tem::MatchErrors::midpoint_distance, 1);
  put("axis_angle_deg", &tem::MatchErrors::axis_angle, 180.0 / M_PI);
  put("radius_error", &tem::MatchErrors::radius_error, 1);
  put("axis_offset", &tem::MatchErrors::axis_offset, 1);
  return m;
}

// an evaluation in the model's report.json: a metric with nothing to
// measure is null, and null_reasons says why
json EvaluationJson(const tem::Evaluation& ev) {
  json members = json::array();
  for (const tem::MemberError& e : ev.members) members.push_back(MemberJson(e));
  json j = {{"true_members", ev.true_members},
            {"visible_members", ev.visible_members},
            {"found", ev.found},
            {"model_members", ev.model_members},
            {"real", ev.real},
            {"split", ev.split},
            {"merged", ev.merged},
            {"unmatched", ev.unmatched},
            {"null_reasons", json::object()}};
  PutMetric(&j, "recall", ev.recall, ev.recall_null_reason);
  PutMetric(&j, "precision", ev.precision, ev.precision_null_reason);
  const auto put = [&](const char* key, double tem::ErrorMeans::*field,
                       double scale) {
    const std::optional<double> v =
        ev.means ? std::optional<double>(scale * ((*ev.means).*field))
                 : std::nullopt;
    PutMetric(&j, key, v, ev.means_null_reason);
  };
  put("mean_length_error", &tem::ErrorMeans::mean_length_error, 1);
  put("mean_relative_length_error",
      &tem::ErrorMeans::mean_relative_length_error, 1);
  put("mean_midpoint_distance", &tem::ErrorMeans::mean_midpoint_distance, 1);
  put("mean_axis_angle_deg", &tem::ErrorMeans::mean_axis_angle, 180.0 / M_PI);
  put("mean_radius_error", &tem::ErrorMeans::mean_radius_error, 1);
  put("mean_axis_offset", &tem::ErrorMeans::mean_axis_offset, 1);
  put("max_axis_offset", &tem::ErrorMeans::max_axis_offset, 1);
  j["members"] = members;
  return j;
}

// ------------------------------------------------------------ figures --

// One figure: a metric per true member, initial vs. TEM (and the truth).
struct Figure {
  const char* name;
  const char* ylabel;
  const char* title;
  double tem::MatchErrors::*field;
  double scale;    // from SI units to the figure's
  bool has_truth;  // also draws the true value (the length figure)

  // the value drawn for a true member; none when nothing matched it
  std::optional<double> Value(const tem::MemberError& e) const {
    if (!e.errors) return std::nullopt;
    return scale * ((*e.errors).*field);
  }
};

const std::vector<Figure>& Figures() {
  static const std::vector<Figure> figures = {
      {"length", "length (m)", "Member length: true, initial model, TEM",
       &tem::MatchErrors::model_length, 1, true},
      {"relative_length_error", "relative length error (%)",
       "Relative length error", &tem::MatchErrors::relative_length_error, 100,
       false},
      {"midpoint_error", "axis-midpoint distance (mm)",
       "Axis-midpoint distance", &tem::MatchErrors::midpoint_distance, 1000,
       false},
      {"axis_angle", "axis angle (deg)", "Angle between modelled and true axis",
       &tem::MatchErrors::axis_angle, 180 / M_PI, false},
      {"radius_error", "radius error (mm)", "Radius error",
       &tem::MatchErrors::radius_error, 1000, false}};
  return figures;
}

// the data behind every figure, one row per true member: an empty cell
// where a model matched nothing, and why in the last column (null_reasons)
std::string MetricsCsv(const tem::Evaluation& initial,
                       const tem::Evaluation& tem) {
  std::string csv = "member,true_length";
  for (const Figure& f : Figures()) {
    csv += fmt::format(",initial_{0},tem_{0}", f.name);
  }
  csv += ",null_reasons\n";
  for (size_t k = 0; k < initial.members.size(); ++k) {
    const tem::MemberError& a = initial.members[k];
    const tem::MemberError& b = tem.members[k];
    csv +=
        fmt::format("{},{:.6f}", internal::CsvField(a.true_id), a.true_length);
    std::vector<std::pair<std::string, std::string>> empty;
    for (const Figure& f : Figures()) {
      for (const auto& [model, e] : {std::pair{"initial", &a}, {"tem", &b}}) {
        const std::optional<double> v = f.Value(*e);
        csv += v ? fmt::format(",{:.6f}", *v) : ",";
        if (!v)
          empty.emplace_back(fmt::format("{}_{}", model, f.name),
                             e->errors_null_reason);
      }
    }
    csv += "," + internal::NullReasonsField(empty) + "\n";
  }
  return csv;
}

// a figure's gnuplot script, or why there is nothing to draw
struct FigurePlot {
  std::string script;
  std::string why_empty;
};

// One bar series of a figure: column `column` of metrics.csv. A series
// without any value draws no bar, and gnuplot leaves it out of the key, so
// its key entry (with the reason) is a separate `keyentry` clause.
struct Series {
  std::string data;  // the plot clause without its file
  std::string key;   // a keyentry clause, or ""
};

Series SeriesOf(const std::string& label, const char* color, int column,
                const tem::Evaluation& ev, const Figure& f) {
  bool any = false;
  for (const tem::MemberError& e : ev.members) any |= f.Value(e).has_value();
  if (any) {
    return {fmt::format("every ::1 using {} title {} lc rgb '{}'", column,
                        internal::GpString(label), color),
            ""};
  }
  return {fmt::format("every ::1 using {} notitle lc rgb '{}'", column, color),
          fmt::format("keyentry with boxes lc rgb '{}' title {}", color,
                      internal::GpString(fmt::format("{}: no value ({})", label,
                                                     ev.means_null_reason)))};
}

// The gnuplot script of figure i: a clustered histogram over the rows of
// ../metrics.csv, one group per true member at x = its row (0, 1, ...),
// labelled with its id. Every clause skips the header row (`every ::1`),
// so that all bars of a member share its group; an empty cell (nothing
// matched) draws no bar.
FigurePlot FigureScript(const Figure& f, size_t i,
                        const tem::Evaluation& initial,
                        const tem::Evaluation& tem) {
  bool any = f.has_truth;
  for (const tem::Evaluation* ev : {&initial, &tem}) {
    for (const tem::MemberError& e : ev->members) any |= f.Value(e).has_value();
  }
  if (!any) {
    const std::string& a = initial.means_null_reason;
    const std::string& b = tem.means_null_reason;
    return {"", "no value to draw: " +
                    (a == b ? a : fmt::format("initial: {}; TEM: {}", a, b))};
  }
  std::string tics;
  for (size_t k = 0; k < initial.members.size(); ++k) {
    tics += fmt::format("{}{} {}", k == 0 ? "" : ", ",
                        internal::GpString(initial.members[k].true_id), k);
  }
  // columns of metrics.csv: 1 member, 2 true length, then pairs
  const int initial_col = 3 + 2 * static_cast<int>(i);
  std::string script = fmt::format(
      "# climbsim model: {0}; data: ../metrics.csv; render with: gnuplot "
      "{1}.gp\n"
      "if (!exists(\"outfile\")) outfile = '{1}.png'\n"
      "set terminal pngcairo size 960,540 noenhanced font 'sans,11'\n"
      "set output outfile\n"
      "set datafile separator ','\n"
      "set style data histogram\n"
      "set style histogram cluster gap 1\n"
      "set style fill solid 0.85 border -1\n"
      "set boxwidth 0.9\n"
      "set key top left\n"
      "set grid ytics\n"
      "set yrange [0:*]\n"
      "set title {2}\n"
      "set xlabel 'true member'\n"
      "set ylabel {3}\n"
      "set xtics ({4})\n",
      f.title, f.name, internal::GpString(f.title),
      internal::GpString(f.ylabel), tics);
  // the first clause names the file, the other data clauses read the same
  // one (''); key entries of empty series come last
  const Series initial_bars =
      SeriesOf("initial", "#e08030", initial_col, initial, f);
  const Series tem_bars = SeriesOf("TEM", "#3070c0", initial_col + 1, tem, f);
  std::vector<std::string> clauses;
  if (f.has_truth) {
    clauses.push_back("every ::1 using 2 title 'true' lc rgb '#444444'");
  }
  clauses.push_back(initial_bars.data);
  clauses.push_back(tem_bars.data);
  std::string keys;
  for (const Series* b : {&initial_bars, &tem_bars}) {
    if (!b->key.empty()) keys += ", \\\n     " + b->key;
  }
  script += fmt::format("plot '../metrics.csv' {}{}\n",
                        fmt::join(clauses, ", \\\n     '' "), keys);
  return {script, ""};
}

// draws figures/<name>.png from its script through a temporary name;
// returns the file written, or what went wrong
json RenderFigure(const fs::path& fig_dir, const std::string& name) {
  const std::string tmp = name + ".png.tmp";
  ProcessSpec gnuplot;
  gnuplot.argv = {"gnuplot", "-e", fmt::format("outfile='{}'", tmp),
                  name + ".gp"};
  gnuplot.working_dir = fig_dir;
  const int status = RunProcess(gnuplot);
  if (!Succeeded(status) || !fs::exists(fig_dir / tmp)) {
    std::error_code ec;
    fs::remove(fig_dir / tmp, ec);
    return {{"figure", name},
            {"error", "gnuplot " + DescribeWaitStatus(status)}};
  }
  fs::rename(fig_dir / tmp, fig_dir / (name + ".png"));
  return "figures/" + name + ".png";
}

// metrics.csv, and per metric figures/<name>.gp (kept, to re-render or
// read) and its PNG; returns the figures written, failed or skipped
json WriteFigures(const fs::path& dir, const tem::Evaluation& initial,
                  const tem::Evaluation& tem) {
  models::WriteFileAtomically(dir / "metrics.csv", MetricsCsv(initial, tem));
  const fs::path fig_dir = dir / "figures";
  fs::create_directories(fig_dir);
  const bool render = !FindProgram("gnuplot").empty();
  json written = json::array();
  for (size_t i = 0; i < Figures().size(); ++i) {
    const std::string name = Figures()[i].name;
    const FigurePlot plot = FigureScript(Figures()[i], i, initial, tem);
    if (plot.script.empty()) {
      written.push_back({{"figure", name}, {"skipped", plot.why_empty}});
      continue;
    }
    models::WriteFileAtomically(fig_dir / (name + ".gp"), plot.script);
    if (render) written.push_back(RenderFigure(fig_dir, name));
  }
  if (!render) {
    return {{"skipped",
             "gnuplot not found (Debian package gnuplot-nox); the scripts "
             "are in figures/*.gp"}};
  }
  return written;
}

// the model's report.json
json ModelReport(const Modelled& m, const ModellingConfig& config,
                 const CloudInfo& cloud) {
  json report;
  report["cloud"] = {{"file", cloud.file}, {"points", cloud.points}};
  if (cloud.points_in_file)
    report["cloud"]["points_in_file"] = *cloud.points_in_file;
  if (cloud.dropped_nonfinite)
    report["cloud"]["dropped_nonfinite"] = *cloud.dropped_nonfinite;
  report["parameters"] = ParametersJson(config);
  report["points"] = {{"in", m.initial.points_in},
                      {"working", m.initial.points_working},
                      {"after_planes", m.initial.points_after_planes},
                      {"unexplained", m.initial.points_unexplained}};
  json planes = json::array();
  for (const auto& p : m.initial.planes) {
    planes.push_back({{"coefficients",
                       {p.coefficients[0], p.coefficients[1], p.coefficients[2],
                        p.coefficients[3]}},
                      {"inliers", p.inliers},
                      {"fill", p.fill}});
  }
  json cylinders = json::array();
  for (const auto& c : m.initial.cylinders) {
    cylinders.push_back({{"point", Vec(c.point)},
                         {"direction", Vec(c.direction)},
                         {"radius", c.radius},
                         {"inliers", c.inliers},
                         {"members", c.runs}});
  }
  report["initial"] = {{"members", m.initial.members.size()},
                       {"planes", planes},
                       {"cylinders", cylinders},
                       {"stop_reason", m.initial.stop_reason}};
  return report;
}

// what TEM did to every member, and the stage timings
void AddTemReport(const Modelled& m, json* report) {
  json completions = json::array();
  for (const auto& c : m.tem.completions) {
    completions.push_back({{"initial_id", c.initial_id},
                           {"slides", {c.slides_a, c.slides_b}},
                           {"extended", {c.extended_a, c.extended_b}},
                           {"points_collected", c.points_collected}});
  }
  json merged = json::object();
  for (size_t k = 0; k < m.tem.members.size(); ++k)
    merged[m.tem.members[k].id] = m.tem.merged_from[k];
  const auto listed = [](const std::vector<models::Member>& members) {
    json out = json::array();
    for (const models::Member& p : members)
      out.push_back({{"a", Vec(p.a)}, {"b", Vec(p.b)}, {"radius", p.radius}});
    return out;
  };
  (*report)["tem"] = {{"members", m.tem.members.size()},
                      {"completions", completions},
                      {"merged_from", merged},
                      {"joint_pieces", listed(m.tem.joint_pieces)},
                      {"doubled", listed(m.tem.doubled)},
                      {"split_at_joints", listed(m.tem.split)}};
  const ModelTimings t = ModelTimingsOf(m);
  (*report)["timings"] = {
      {"normals", t.normals},     {"planes", t.planes},
      {"cylinders", t.cylinders}, {"initial_total", t.initial_total},
      {"sliding", t.sliding},     {"merging", t.merging},
      {"tem_total", t.tem_total}};
  if (m.initial.members.empty()) {
    (*report)["empty_model_reason"] = m.initial.stop_reason;
  }
}

// the model's report.json: parameters, points, what TEM did, timings and
// the evaluation when there is one, figures (written by the caller) aside
json ReportWithoutFigures(const Modelled& m, const ModellingConfig& config,
                          const CloudInfo& cloud) {
  json report = ModelReport(m, config, cloud);
  AddTemReport(m, &report);
  report["figures"] = json::array();
  if (m.initial_eval && m.tem_eval) {
    report["evaluation"] = {{"initial", EvaluationJson(*m.initial_eval)},
                            {"tem", EvaluationJson(*m.tem_eval)}};
  } else {
    report["evaluation"] = nullptr;
    report["evaluation_skipped"] = "no ground truth (--truth truss.json)";
  }
  return report;
}

// a truss's members as members.json and initial.json hold them
std::string MembersJson(const std::vector<models::Member>& members) {
  models::Truss t;
  t.members = members;
  return models::TrussToJson(t);
}

}  // namespace

std::string ModelReportJson(const Modelled& m, const ModellingConfig& config,
                            const CloudInfo& cloud) {
  return ReportWithoutFigures(m, config, cloud).dump(2) + "\n";
}

void WriteModelOutputs(const fs::path& dir, const Modelled& m,
                       const ModellingConfig& config, const CloudInfo& cloud) {
  models::WriteFileAtomically(dir / "initial.json",
                              MembersJson(m.initial.members));
  models::WriteFileAtomically(dir / "members.json", MembersJson(m.tem.members));
  json report = ReportWithoutFigures(m, config, cloud);
  if (m.initial_eval && m.tem_eval)
    report["figures"] = WriteFigures(dir, *m.initial_eval, *m.tem_eval);
  models::WriteFileAtomically(dir / "report.json", report.dump(2) + "\n");
}

}  // namespace climb::scenarios
