#include <fmt/format.h>

#include <chrono>
#include <cmath>

#include "scenarios/stages.h"
#include "sensors/renderer.h"

namespace climb::scenarios {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

sensors::Dataset ReadMappableDataset(const std::filesystem::path& dir) {
  if (!std::filesystem::is_directory(dir)) {
    throw UsageError(fmt::format("dataset '{}' is not a folder", dir.string()));
  }
  sensors::Dataset dataset = sensors::ReadDataset(dir);
  if (dataset.frames.empty()) {
    throw UsageError(
        fmt::format("{}: depth.txt lists no frames", dir.string()));
  }
  return dataset;
}

tem::MapResult MapDataset(const sensors::Dataset& dataset,
                          const tem::MappingOptions& options, bool remove_robot,
                          const ProgressFn& progress) {
  const bool estimated = options.poses == tem::PoseSource::kEstimated;
  for (size_t i = 0; i < dataset.frames.size(); ++i) {
    if (!dataset.frames[i].X_WO) {
      throw std::invalid_argument(fmt::format(
          "{}: depth frame {} ({}) has no pose within 20 ms in "
          "groundtruth.txt; mapping needs X_WO of every frame (--poses truth "
          "uses it, --poses odometry simulates drift from it)",
          dataset.dir.string(), i, dataset.frames[i].depth_file));
    }
    if (estimated && dataset.frames[i].rgb_file.empty()) {
      throw std::invalid_argument(fmt::format(
          "{}: depth frame {} ({}) has no colour image within 20 ms in "
          "rgb.txt; estimated poses register the colour and depth images "
          "(write the dataset with `climbsim dataset --rgb`, or map with "
          "poses: truth or odometry)",
          dataset.dir.string(), i, dataset.frames[i].depth_file));
    }
  }
  tem::Mapper mapper(dataset.K, options);
  const int total = static_cast<int>(dataset.frames.size());
  for (int i = 0; i < total; ++i) {
    const models::DepthImage full = dataset.LoadDepth(i);
    models::DepthImage depth = full;
    // robot self-filtering: the robot's own body is not truss (the
    // simulated Climbot knows where it is; the masks say which pixels)
    if (remove_robot && !dataset.frames[i].mask_file.empty())
      sensors::DropRobotPixels(dataset.LoadMask(i), &depth);
    std::optional<models::RgbImage> rgb;
    if (estimated) rgb = dataset.LoadRgb(i);
    mapper.Add(depth, *dataset.frames[i].X_WO, dataset.frames[i].timestamp,
               rgb ? &*rgb : nullptr, &full);
    if (progress) progress(i + 1, total);
  }
  tem::MapResult map = mapper.Finish();
  if (dataset.truth && !map.cloud.empty())
    map.surface = tem::CloudSurfaceDistances(*dataset.truth, map.cloud);
  return map;
}

MapStageRecord MapRecordOf(
    const tem::MappingSummary& s, const tem::MappingOptions& options,
    const std::optional<tem::SurfaceDistances>& surface) {
  MapStageRecord r;
  r.frames = static_cast<int>(s.frames);
  r.poses = tem::ToString(options.poses);
  r.fusion = tem::ToString(options.fusion);
  r.icp = options.icp;
  r.leaf = options.leaf;
  r.points_back_projected = s.points_back_projected;
  r.points_fused = s.points_fused;
  r.points_kept = s.points_kept;
  r.icp_converged = static_cast<int>(s.icp_converged);
  r.seconds_back_projection = s.seconds_back_projection;
  r.seconds_fusion = s.seconds_fusion;
  r.seconds_icp = s.seconds_icp;
  r.seconds_outliers = s.seconds_outliers;
  r.tracking_lost = static_cast<int>(s.tracking_lost.size());
  r.loops_kept = static_cast<int>(s.loops_kept);
  r.loops_tried = static_cast<int>(s.loops_tried);
  r.refinements_refused = static_cast<int>(s.refinements_refused);
  r.seconds_tracking = s.seconds_tracking;
  if (s.frames > 0) {
    r.ate_rmse = s.trajectory.ate_rmse;
    r.ate_max = s.trajectory.ate_max;
    r.rpe_per_second = s.trajectory.rpe_per_second;
    r.rpe_per_metre = s.trajectory.rpe_per_metre;
  }
  if (surface) {
    r.surface_median = surface->median;
    r.surface_p90 = surface->p90;
    r.truss_surface_median = surface->truss_median;
    r.truss_surface_p90 = surface->truss_p90;
  }
  return r;
}

Modelled ModelCloud(const tem::PointCloud& cloud, const ModellingConfig& config,
                    const models::Truss* truth,
                    const std::function<void(std::string_view)>& on_stage) {
  Modelled m;
  if (on_stage) on_stage("initial");
  m.initial = tem::ModelInitial(cloud, config.initial);
  if (on_stage) on_stage("tem");
  const auto t0 = Clock::now();
  m.tem = tem::CompleteMembers(m.initial.cloud, m.initial.members,
                               m.initial.member_points, config.tem,
                               m.initial.normals);
  m.tem_seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  if (truth) {
    if (on_stage) on_stage("evaluation");
    m.initial_eval =
        tem::Evaluate(*truth, m.initial.members, &cloud, config.evaluation);
    m.tem_eval =
        tem::Evaluate(*truth, m.tem.members, &cloud, config.evaluation);
  }
  return m;
}

ModelTimings ModelTimingsOf(const Modelled& m) {
  ModelTimings t;
  t.normals = m.initial.seconds_normals;
  t.planes = m.initial.seconds_planes;
  t.cylinders = m.initial.seconds_cylinders;
  t.initial_total = m.initial.seconds_total;
  t.sliding = m.tem.seconds_sliding;
  t.merging = m.tem.seconds_merging;
  t.tem_total = m.tem_seconds;
  return t;
}

namespace {

// a metric for a log line: its value, or "—" and why it has none
std::string ValueOr(const std::optional<double>& v, const std::string& value,
                    const std::string& reason) {
  return v ? value : fmt::format("— ({})", reason);
}

// one model's errors, recall and precision on one line (the errors share
// one reason when there are none)
std::string EvaluationLine(const char* name, const tem::Evaluation& e) {
  std::string errors;
  if (e.means) {
    const tem::ErrorMeans& m = *e.means;
    errors = fmt::format(
        "length error {:.2f}% ({:.1f} mm), midpoint {:.1f} mm, angle {:.2f} "
        "deg, radius {:.1f} mm",
        100 * m.mean_relative_length_error, 1e3 * m.mean_length_error,
        1e3 * m.mean_midpoint_distance, m.mean_axis_angle * 180 / M_PI,
        1e3 * m.mean_radius_error);
  } else {
    errors = fmt::format("length error —, midpoint —, angle —, radius — ({})",
                         e.means_null_reason);
  }
  const std::string recall =
      ValueOr(e.recall, fmt::format("{:.0f}%", 100 * e.recall.value_or(0)),
              e.recall_null_reason);
  const std::string precision = ValueOr(
      e.precision, fmt::format("{:.0f}%", 100 * e.precision.value_or(0)),
      e.precision_null_reason);
  return fmt::format(
      "  {:<8} {}; recall {}, precision {}; {} split, {} "
      "merged\n",
      name, errors, recall, precision, e.split, e.merged);
}

}  // namespace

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
  if (m.initial_eval && m.tem_eval) {
    s += EvaluationLine("initial", *m.initial_eval);
    s += EvaluationLine("TEM", *m.tem_eval);
  }
  return s;
}

ModelQuality QualityOf(const tem::Evaluation& e) {
  ModelQuality q;
  q.members = static_cast<int>(e.model_members);
  q.split = static_cast<int>(e.split);
  q.merged = static_cast<int>(e.merged);
  q.recall = e.recall;
  if (!e.recall) q.null_reasons["recall"] = e.recall_null_reason;
  q.precision = e.precision;
  if (!e.precision) q.null_reasons["precision"] = e.precision_null_reason;
  if (e.means) {
    const tem::ErrorMeans& m = *e.means;
    q.mean_relative_length_error = m.mean_relative_length_error;
    q.mean_length_error = m.mean_length_error;
    q.mean_midpoint_distance = m.mean_midpoint_distance;
    q.mean_axis_angle = m.mean_axis_angle;
    q.mean_radius_error = m.mean_radius_error;
    q.mean_axis_offset = m.mean_axis_offset;
    q.max_axis_offset = m.max_axis_offset;
  }
  // every error metric left empty shares the reason of the means
  for (const auto& [name, metric] : QualityMetrics()) {
    if (!(q.*metric) && !q.null_reasons.count(name))
      q.null_reasons[name] = e.means_null_reason;
  }
  return q;
}

std::optional<double> GroundFromPlanes(const tem::InitialResult& initial) {
  std::optional<double> ground;
  for (const tem::PlaneInfo& p : initial.planes) {
    const Eigen::Vector3d n = p.coefficients.head<3>();
    if (std::abs(n.z()) < 0.95 * n.norm()) continue;
    const double z = -p.coefficients[3] / n.z();
    if (!ground || z < *ground) ground = z;
  }
  return ground;
}

}  // namespace climb::scenarios
