#include "model_command.h"

#include <fmt/format.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>

#include "cli_common.h"
#include "output_dir.h"
#include "sensors/renderer.h"
#include "tem/point_cloud.h"

namespace climb::cli {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point since) {
  return std::chrono::duration<double>(Clock::now() - since).count();
}

json Vec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

std::string Dump(const json& j) { return j.dump(2) + "\n"; }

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
json WriteFigures(const fs::path& dir, const tem::Evaluation& initial,
                  const tem::Evaluation& tem) {
  const auto or_nan = [](const tem::MemberError& e, double v) {
    return e.matched.empty() ? NAN : v;
  };
  const std::vector<Figure> figures = {
      {"length", "length (m)", "Member length: true, initial model, TEM",
       [&](const tem::MemberError& e) { return or_nan(e, e.model_length); },
       true},
      {"relative_length_error", "relative length error (%)",
       "Relative length error",
       [&](const tem::MemberError& e) {
         return or_nan(e, 100 * e.relative_length_error);
       },
       false},
      {"midpoint_error", "axis-midpoint distance (mm)",
       "Axis-midpoint distance",
       [&](const tem::MemberError& e) {
         return or_nan(e, 1000 * e.midpoint_distance);
       },
       false},
      {"axis_angle", "axis angle (deg)", "Angle between modelled and true axis",
       [&](const tem::MemberError& e) {
         return or_nan(e, e.axis_angle * 180 / M_PI);
       },
       false},
      {"radius_error", "radius error (mm)", "Radius error",
       [&](const tem::MemberError& e) {
         return or_nan(e, 1000 * e.radius_error);
       },
       false}};

  // the data behind every figure, as CSV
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
  WriteText(dir, "metrics.csv", csv);

  json written = json::array();
  const fs::path fig_dir = dir / "figures";
  fs::create_directories(fig_dir);
  if (std::system("command -v gnuplot > /dev/null 2>&1") != 0) {
    return {{"skipped", "gnuplot not found (Debian package gnuplot-nox)"}};
  }
  for (size_t i = 0; i < figures.size(); ++i) {
    const Figure& f = figures[i];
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
          "'#444444', '' using {} title 'initial' lc rgb '#e08030', '' using "
          "{} title 'TEM' lc rgb '#3070c0'\n",
          initial_col, initial_col + 1);
    } else {
      script += fmt::format(
          "plot '../metrics.csv' every ::1 using {}:xtic(1) title 'initial' lc "
          "rgb "
          "'#e08030', '' using {} title 'TEM' lc rgb '#3070c0'\n",
          initial_col, initial_col + 1);
    }
    WriteText(fig_dir, std::string(f.name) + ".gp", script);
    const std::string cmd =
        fmt::format("cd {} && gnuplot {}.gp > /dev/null 2>&1",
                    ShellQuote(fig_dir.string()), ShellQuote(f.name));
    const int rc = std::system(cmd.c_str());
    fs::remove(fig_dir / (std::string(f.name) + ".gp"));
    const fs::path tmp = fig_dir / (std::string(f.name) + ".png.tmp");
    if (rc != 0 || !fs::exists(tmp)) {
      std::error_code ec;
      fs::remove(tmp, ec);
      written.push_back({{"figure", f.name}, {"error", "gnuplot failed"}});
      continue;
    }
    fs::rename(tmp, fig_dir / (std::string(f.name) + ".png"));
    written.push_back(fmt::format("figures/{}.png", f.name));
  }
  return written;
}

}  // namespace

// ---------------------------------------------------------------- map --

tem::MapResult MapDataset(const sensors::Dataset& dataset,
                          const tem::MappingOptions& options, bool remove_robot,
                          const ProgressFn& progress) {
  for (size_t i = 0; i < dataset.frames.size(); ++i) {
    if (!dataset.frames[i].X_WO) {
      throw UsageError(fmt::format(
          "{}: depth frame {} ({}) has no pose within 20 ms in "
          "groundtruth.txt; mapping needs X_WO of every frame (--poses truth "
          "uses it, --poses odometry simulates drift from it)",
          dataset.dir.string(), i, dataset.frames[i].depth_file));
    }
  }
  tem::Mapper mapper(dataset.K, options);
  const int total = static_cast<int>(dataset.frames.size());
  for (int i = 0; i < total; ++i) {
    models::DepthImage depth = dataset.LoadDepth(i);
    // robot self-filtering: the robot's own body is not truss (the
    // simulated Climbot knows where it is; the masks say which pixels)
    if (remove_robot && !dataset.frames[i].mask_file.empty()) {
      const models::LabelImage mask = dataset.LoadMask(i);
      for (size_t p = 0; p < depth.depth.size(); ++p) {
        const int label = mask.label[p];
        if (label >= sensors::kLabelRobotBase &&
            label < sensors::kLabelRobotBase + 10000) {
          depth.depth[p] = 0.0f;
        }
      }
    }
    mapper.Add(depth, *dataset.frames[i].X_WO);
    if (progress) progress(i + 1, total);
  }
  return mapper.Finish();
}

json MappingJson(const tem::MappingSummary& s,
                 const tem::MappingOptions& options) {
  json j = {{"frames", s.frames},
            {"poses", tem::ToString(options.poses)},
            {"icp", options.icp},
            {"leaf", options.leaf},
            {"points_back_projected", s.points_back_projected},
            {"points_fused", s.points_fused},
            {"points_kept", s.points_kept},
            {"icp_converged", s.icp_converged},
            {"seconds",
             {{"back_projection", s.seconds_back_projection},
              {"fusion", s.seconds_fusion},
              {"icp", s.seconds_icp},
              {"outliers", s.seconds_outliers}}}};
  j["ate_rmse"] = s.ate_rmse ? json(*s.ate_rmse) : json(nullptr);
  j["ate_max"] = s.ate_max ? json(*s.ate_max) : json(nullptr);
  return j;
}

void AddMapOptions(CLI::App* app, MapArgs* a) {
  app->add_option("dataset", a->dataset,
                  "TUM RGB-D dataset folder with intrinsics.json (ours or a "
                  "real one)")
      ->required();
  app->add_option("--out", a->out, "output cloud, .pcd (binary) or .ply")
      ->required();
  app->add_option("--poses", a->poses,
                  "frame poses: truth (groundtruth.txt) or odometry (truth "
                  "with seeded drift)")
      ->check(CLI::IsMember({"truth", "odometry"}));
  app->add_flag("--icp", a->icp,
                "register each frame to the map so far (PCL ICP)");
  app->add_option("--leaf", a->leaf,
                  "voxel-grid leaf in metres (default 0.005)");
  app->add_option("--seed", a->seed, "seed of the odometry drift")
      ->check(IntegerIn(0, std::numeric_limits<long long>::max(),
                        "a non-negative integer"));
  app->add_option("--config", a->config,
                  "modelling config (YAML with a mapping: section)");
  app->add_flag("--keep-robot", a->keep_robot,
                "keep the robot's pixels (by default frames with masks drop "
                "them: robot self-filtering)");
}

int RunMap(const MapArgs& a, const ProgressFn& progress) {
  const fs::path out(a.out);
  {
    std::string ext = out.extension().string();
    for (char& c : ext) c = static_cast<char>(std::tolower(c));
    if (ext != ".pcd" && ext != ".ply") {
      throw UsageError(fmt::format(
          "--out {}: expected a file name ending in .pcd or .ply", a.out));
    }
    const fs::path parent = out.parent_path().empty() ? "." : out.parent_path();
    if (!fs::is_directory(parent)) {
      throw UsageError(fmt::format("--out {}: folder {} does not exist", a.out,
                                   parent.string()));
    }
  }
  scenarios::ModellingConfig config;
  if (!a.config.empty()) config = scenarios::LoadModellingConfig(a.config);
  tem::MappingOptions& o = config.mapping;
  if (!a.poses.empty()) o.poses = tem::PoseSourceFromString(a.poses);
  if (a.icp) o.icp = true;
  if (a.leaf >= 0 || a.leaf < -1) o.leaf = a.leaf;
  if (a.seed >= 0) o.seed = static_cast<std::uint64_t>(a.seed);
  o.Validate();
  if (!fs::is_directory(a.dataset)) {
    throw UsageError(fmt::format("dataset '{}' is not a folder", a.dataset));
  }
  const sensors::Dataset dataset = sensors::ReadDataset(a.dataset);
  if (dataset.frames.empty()) {
    throw UsageError(fmt::format("{}: depth.txt lists no frames", a.dataset));
  }
  const auto t0 = Clock::now();
  const tem::MapResult map = MapDataset(dataset, o, !a.keep_robot, progress);
  tem::WriteCloud(map.cloud, out);
  const tem::MappingSummary& s = map.summary;
  fmt::print(
      "map of {}: {} frames, {} points back-projected, {} after the {:g} mm "
      "voxel grid, {} after outlier removal, in {:.2f} s\n",
      a.dataset, s.frames, s.points_back_projected, s.points_fused,
      o.leaf * 1e3, s.points_kept, Seconds(t0));
  fmt::print("  poses {}{}; trajectory error (ATE RMSE) {}\n",
             tem::ToString(o.poses), o.icp ? " + ICP" : "",
             s.ate_rmse ? fmt::format("{:.1f} mm (max {:.1f} mm)",
                                      *s.ate_rmse * 1e3, *s.ate_max * 1e3)
                        : std::string("unknown"));
  if (o.icp) {
    fmt::print("  ICP converged on {} of {} frames\n", s.icp_converged,
               s.frames > 0 ? s.frames - 1 : 0);
  }
  fmt::print("wrote {}\n", out.string());
  return 0;
}

// -------------------------------------------------------------- model --

json ModelCloud(const tem::PointCloud& cloud,
                const scenarios::ModellingConfig& config,
                const models::Truss* truth, const fs::path& dir,
                const json& cloud_info, Modelled* out) {
  Modelled m;
  m.initial = tem::ModelInitial(cloud, config.initial);
  const auto t0 = Clock::now();
  m.tem = tem::CompleteMembers(m.initial.cloud, m.initial.members,
                               m.initial.member_points, config.tem,
                               m.initial.normals);
  const double tem_seconds = Seconds(t0);
  if (truth) {
    m.initial_eval =
        tem::Evaluate(*truth, m.initial.members, &cloud, config.evaluation);
    m.tem_eval =
        tem::Evaluate(*truth, m.tem.members, &cloud, config.evaluation);
  }

  WriteText(dir, "initial.json", MembersJson(m.initial.members));
  WriteText(dir, "members.json", MembersJson(m.tem.members));

  json report;
  report["cloud"] = cloud_info;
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
  report["initial"] = {{"members", m.initial.members.size()},
                       {"planes", planes},
                       {"cylinders", cylinders},
                       {"stop_reason", m.initial.stop_reason}};
  report["tem"] = {{"members", m.tem.members.size()},
                   {"completions", completions},
                   {"merged_from", merged}};
  report["timings"] = {{"normals", m.initial.seconds_normals},
                       {"planes", m.initial.seconds_planes},
                       {"cylinders", m.initial.seconds_cylinders},
                       {"initial_total", m.initial.seconds_total},
                       {"sliding", m.tem.seconds_sliding},
                       {"merging", m.tem.seconds_merging},
                       {"tem_total", tem_seconds}};
  if (m.initial.members.empty()) {
    report["empty_model_reason"] = m.initial.stop_reason;
  }
  if (truth) {
    report["evaluation"] = {{"initial", EvaluationJson(*m.initial_eval)},
                            {"tem", EvaluationJson(*m.tem_eval)}};
    report["figures"] = WriteFigures(dir, *m.initial_eval, *m.tem_eval);
  } else {
    report["evaluation"] = nullptr;
    report["figures"] = json::array();
    report["evaluation_skipped"] = "no ground truth (--truth truss.json)";
  }
  WriteText(dir, "report.json", Dump(report));
  if (out) *out = std::move(m);
  return report;
}

std::string ModelSummary(const Modelled& m) {
  std::string s = fmt::format(
      "  initial  {} planes, {} cylinders, {} members from {} points in "
      "{:.2f} s (normals {:.2f}, planes {:.2f}, cylinders {:.2f})\n",
      m.initial.planes.size(), m.initial.cylinders.size(),
      m.initial.members.size(), m.initial.points_in, m.initial.seconds_total,
      m.initial.seconds_normals, m.initial.seconds_planes,
      m.initial.seconds_cylinders);
  s += fmt::format(
      "  tem      {} members in {:.2f} s (sliding {:.2f}, merging {:.3f})\n",
      m.tem.members.size(), m.tem.seconds_sliding + m.tem.seconds_merging,
      m.tem.seconds_sliding, m.tem.seconds_merging);
  if (m.initial.members.empty()) {
    s += fmt::format("  empty model: {}\n", m.initial.stop_reason);
  }
  if (m.tem_eval) {
    const auto line = [](const char* name, const tem::Evaluation& e) {
      return fmt::format(
          "  {:<8} length error {:.2f}% ({:.1f} mm), midpoint {:.1f} mm, "
          "angle {:.2f} deg, radius {:.1f} mm; recall {:.0f}% precision "
          "{:.0f}%, {} split, {} merged\n",
          name, 100 * e.mean_relative_length_error, 1e3 * e.mean_length_error,
          1e3 * e.mean_midpoint_distance, e.mean_axis_angle * 180 / M_PI,
          1e3 * e.mean_radius_error, 100 * e.recall, 100 * e.precision, e.split,
          e.merged);
    };
    s += line("initial", *m.initial_eval);
    s += line("TEM", *m.tem_eval);
  }
  return s;
}

void AddModelOptions(CLI::App* app, ModelArgs* a) {
  app->add_option("cloud", a->cloud, "point cloud, .pcd or .ply, in metres")
      ->required();
  app->add_option("--out", a->out, "output folder")->required();
  app->add_option("--truth", a->truth,
                  "ground-truth truss.json: adds the error report and figures");
  app->add_option("--config", a->config,
                  "modelling config (YAML with initial:, tem:, evaluation:)");
}

}  // namespace climb::cli

namespace climb::cli {

int RunModel(const ModelArgs& a) {
  scenarios::ModellingConfig config;
  if (!a.config.empty()) config = scenarios::LoadModellingConfig(a.config);
  std::optional<models::Truss> truth;
  if (!a.truth.empty()) truth = models::ReadTrussFile(a.truth);
  tem::CloudReadInfo info;
  const tem::PointCloud cloud = tem::ReadCloud(a.cloud, &info);
  const nlohmann::json cloud_info = {
      {"file", a.cloud},
      {"points_in_file", info.points_in_file},
      {"dropped_nonfinite", info.dropped_nonfinite},
      {"points", cloud.size()}};
  scenarios::StagedOutputDir out(a.out);
  Modelled m;
  ModelCloud(cloud, config, truth ? &*truth : nullptr, out.staging(),
             cloud_info, &m);
  out.Commit();
  fmt::print("model of {}: {} points", a.cloud, cloud.size());
  if (info.dropped_nonfinite > 0) {
    fmt::print(" ({} NaN/inf points dropped)", info.dropped_nonfinite);
  }
  fmt::print("\n{}", ModelSummary(m));
  fmt::print("wrote {}\n", out.final_dir().string());
  return 0;
}

}  // namespace climb::cli
