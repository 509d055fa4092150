#include <fmt/format.h>

#include <cmath>
#include <functional>
#include <nlohmann/json.hpp>

#include "models/files.h"
#include "scenarios/process.h"
#include "scenarios/stages.h"

namespace climb::scenarios {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

json Vec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

json ParametersJson(const scenarios::ModellingConfig& c) {
  const tem::MappingOptions& m = c.mapping;
  const tem::InitialOptions& i = c.initial;
  const tem::TemOptions& t = c.tem;
  const tem::EvaluationOptions& e = c.evaluation;
  return {{"mapping",
           {{"leaf", m.leaf},
            {"min_range", m.min_range},
            {"max_range", m.max_range},
            {"outlier_neighbours", m.outlier_neighbours},
            {"outlier_stddev", m.outlier_stddev},
            {"poses", tem::ToString(m.poses)},
            {"drift",
             {{"translation_per_metre", m.drift.translation_per_metre},
              {"rotation_per_metre", m.drift.rotation_per_metre},
              {"rotation_per_radian", m.drift.rotation_per_radian}}},
            {"seed", m.seed},
            {"icp", m.icp},
            {"icp_max_distance", m.icp_max_distance},
            {"icp_iterations", m.icp_iterations},
            {"icp_leaf", m.icp_leaf}}},
          {"initial",
           {{"leaf", i.leaf},
            {"run_bin", i.run_bin},
            {"run_density", i.run_density},
            {"plane_threshold", i.plane_threshold},
            {"plane_min_fill", i.plane_min_fill},
            {"plane_iterations", i.plane_iterations},
            {"plane_min_share", i.plane_min_share},
            {"max_planes", i.max_planes},
            {"normal_neighbours", i.normal_neighbours},
            {"cylinder_threshold", i.cylinder_threshold},
            {"cylinder_normal_weight", i.cylinder_normal_weight},
            {"cylinder_iterations", i.cylinder_iterations},
            {"radius_min", i.radius_min},
            {"radius_max", i.radius_max},
            {"min_cylinder_points", i.min_cylinder_points},
            {"max_cylinders", i.max_cylinders},
            {"max_rejected", i.max_rejected},
            {"run_gap", i.run_gap},
            {"min_run_length", i.min_run_length},
            {"min_run_points", i.min_run_points}}},
          {"tem",
           {{"lambda", t.lambda},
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
            {"merge_gap", t.merge_gap}}},
          {"evaluation",
           {{"max_angle", e.max_angle},
            {"max_distance", e.max_distance},
            {"min_coverage", e.min_coverage},
            {"visible_distance", e.visible_distance},
            {"min_visible_points", e.min_visible_points}}}};
}

json EvaluationJson(const tem::Evaluation& ev) {
  json members = json::array();
  for (const tem::MemberError& e : ev.members) {
    json m = {{"true_id", e.true_id},
              {"visible", e.visible},
              {"matched", e.matched},
              {"true_length", e.true_length}};
    if (!e.matched.empty()) {
      m["model_length"] = e.model_length;
      m["length_error"] = e.length_error;
      m["relative_length_error"] = e.relative_length_error;
      m["midpoint_distance"] = e.midpoint_distance;
      m["axis_angle_deg"] = e.axis_angle * 180.0 / M_PI;
      m["radius_error"] = e.radius_error;
      m["axis_offset"] = e.axis_offset;
    }
    members.push_back(m);
  }
  return {{"true_members", ev.true_members},
          {"visible_members", ev.visible_members},
          {"found", ev.found},
          {"model_members", ev.model_members},
          {"real", ev.real},
          {"recall", ev.recall},
          {"precision", ev.precision},
          {"split", ev.split},
          {"merged", ev.merged},
          {"unmatched", ev.unmatched},
          {"mean_length_error", ev.mean_length_error},
          {"mean_relative_length_error", ev.mean_relative_length_error},
          {"mean_midpoint_distance", ev.mean_midpoint_distance},
          {"mean_axis_angle_deg", ev.mean_axis_angle * 180.0 / M_PI},
          {"mean_radius_error", ev.mean_radius_error},
          {"mean_axis_offset", ev.mean_axis_offset},
          {"max_axis_offset", ev.max_axis_offset},
          {"members", members}};
}

std::string MembersJson(const std::vector<models::Member>& members) {
  models::Truss t;
  t.members = members;
  return models::TrussToJson(t);
}

// ------------------------------------------------------------ figures --

struct Figure {
  const char* name;
  const char* ylabel;
  const char* title;
  // value for one true member: truth (NaN: no "true" bar), initial, TEM
  std::function<double(const tem::MemberError&)> value;
  bool has_truth;
};

// metrics.csv (one row per true member) and one PNG per metric drawn by
// gnuplot (Debian's gnuplot-nox); returns the figures written
std::vector<Figure> Figures() {
  const auto or_nan = [](const tem::MemberError& e, double v) {
    return e.matched.empty() ? NAN : v;
  };
  return {
      {"length", "length (m)", "Member length: true, initial model, TEM",
       [=](const tem::MemberError& e) { return or_nan(e, e.model_length); },
       true},
      {"relative_length_error", "relative length error (%)",
       "Relative length error",
       [=](const tem::MemberError& e) {
         return or_nan(e, 100 * e.relative_length_error);
       },
       false},
      {"midpoint_error", "axis-midpoint distance (mm)",
       "Axis-midpoint distance",
       [=](const tem::MemberError& e) {
         return or_nan(e, 1000 * e.midpoint_distance);
       },
       false},
      {"axis_angle", "axis angle (deg)", "Angle between modelled and true axis",
       [=](const tem::MemberError& e) {
         return or_nan(e, e.axis_angle * 180 / M_PI);
       },
       false},
      {"radius_error", "radius error (mm)", "Radius error",
       [=](const tem::MemberError& e) {
         return or_nan(e, 1000 * e.radius_error);
       },
       false}};
}

// the data behind every figure, one row per true member
std::string MetricsCsv(const std::vector<Figure>& figures,
                       const tem::Evaluation& initial,
                       const tem::Evaluation& tem) {
  std::string csv = "member,true_length";
  for (const Figure& f : figures) {
    csv += fmt::format(",initial_{0},tem_{0}", f.name);
  }
  csv += "\n";
  for (size_t k = 0; k < initial.members.size(); ++k) {
    const tem::MemberError& a = initial.members[k];
    const tem::MemberError& b = tem.members[k];
    csv += fmt::format("{},{:.6f}", a.true_id, a.true_length);
    for (const Figure& f : figures) {
      csv += fmt::format(",{:.6f},{:.6f}", f.value(a), f.value(b));
    }
    csv += "\n";
  }
  return csv;
}

// The gnuplot script of figure i: a clustered histogram over the rows of
// ../metrics.csv. Every clause skips the header row (`every ::1`), so that
// all bars of a member share its group.
std::string FigureScript(const Figure& f, size_t i) {
  // columns of metrics.csv: 1 member, 2 true length, then pairs
  const int initial_col = 3 + 2 * static_cast<int>(i);
  std::string script = fmt::format(
      "set terminal pngcairo size 960,540 noenhanced font 'sans,11'\n"
      "set output '{}.png.tmp'\n"
      "set datafile separator ','\n"
      "set datafile missing 'nan'\n"
      "set style data histogram\n"
      "set style histogram cluster gap 1\n"
      "set style fill solid 0.85 border -1\n"
      "set boxwidth 0.9\n"
      "set key top left\n"
      "set grid ytics\n"
      "set yrange [0:*]\n"
      "set title '{}'\n"
      "set xlabel 'true member'\n"
      "set ylabel '{}'\n",
      f.name, f.title, f.ylabel);
  if (f.has_truth) {
    script += fmt::format(
        "plot '../metrics.csv' every ::1 using 2:xtic(1) title 'true' lc rgb "
        "'#444444', '' every ::1 using {} title 'initial' lc rgb '#e08030', ",
        initial_col);
  } else {
    // the first clause names the file and the tick labels
    script += fmt::format(
        "plot '../metrics.csv' every ::1 using {}:xtic(1) title 'initial' lc "
        "rgb '#e08030', ",
        initial_col);
  }
  script += fmt::format("'' every ::1 using {} title 'TEM' lc rgb '#3070c0'\n",
                        initial_col + 1);
  return script;
}

// metrics.csv and one PNG per metric; returns the figures written
json WriteFigures(const fs::path& dir, const tem::Evaluation& initial,
                  const tem::Evaluation& tem) {
  const std::vector<Figure> figures = Figures();
  models::WriteFileAtomically(dir / "metrics.csv",
                              MetricsCsv(figures, initial, tem));
  const fs::path fig_dir = dir / "figures";
  fs::create_directories(fig_dir);
  if (FindProgram("gnuplot").empty()) {
    return {{"skipped", "gnuplot not found (Debian package gnuplot-nox)"}};
  }
  json written = json::array();
  for (size_t i = 0; i < figures.size(); ++i) {
    const std::string name = figures[i].name;
    const fs::path script = fig_dir / (name + ".gp");
    models::WriteFileAtomically(script, FigureScript(figures[i], i));
    ProcessSpec gnuplot;
    gnuplot.argv = {"gnuplot", name + ".gp"};
    gnuplot.working_dir = fig_dir;
    const int status = RunProcess(gnuplot);
    fs::remove(script);
    const fs::path tmp = fig_dir / (name + ".png.tmp");
    if (!Succeeded(status) || !fs::exists(tmp)) {
      std::error_code ec;
      fs::remove(tmp, ec);
      written.push_back({{"figure", name},
                         {"error", "gnuplot " + DescribeWaitStatus(status)}});
      continue;
    }
    fs::rename(tmp, fig_dir / (name + ".png"));
    written.push_back("figures/" + name + ".png");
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
  (*report)["tem"] = {{"members", m.tem.members.size()},
                      {"completions", completions},
                      {"merged_from", merged}};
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

}  // namespace

void WriteModelOutputs(const fs::path& dir, const Modelled& m,
                       const ModellingConfig& config, const CloudInfo& cloud) {
  models::WriteFileAtomically(dir / "initial.json",
                              MembersJson(m.initial.members));
  models::WriteFileAtomically(dir / "members.json", MembersJson(m.tem.members));
  json report = ModelReport(m, config, cloud);
  AddTemReport(m, &report);
  if (m.initial_eval && m.tem_eval) {
    report["evaluation"] = {{"initial", EvaluationJson(*m.initial_eval)},
                            {"tem", EvaluationJson(*m.tem_eval)}};
    report["figures"] = WriteFigures(dir, *m.initial_eval, *m.tem_eval);
  } else {
    report["evaluation"] = nullptr;
    report["figures"] = json::array();
    report["evaluation_skipped"] = "no ground truth (--truth truss.json)";
  }
  models::WriteFileAtomically(dir / "report.json", report.dump(2) + "\n");
}

}  // namespace climb::scenarios
