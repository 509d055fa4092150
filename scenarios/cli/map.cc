// climbsim map: a TUM RGB-D dataset fused into one point cloud.

#include <fmt/format.h>

#include <chrono>
#include <limits>
#include <memory>

#include "command.h"
#include "common.h"
#include "models/files.h"
#include "scenarios/stages.h"
#include "sensors/dataset.h"

namespace climb::cli {
namespace {

namespace fs = std::filesystem;

struct MapArgs {
  std::string dataset;
  std::string out;
  std::string poses;       // default: the config's (truth)
  std::string fusion;      // default: the config's (voxel)
  std::string trajectory;  // default: trajectory.txt beside --out
  bool icp{false};
  double leaf{-1};     // default: the config's (5 mm)
  long long seed{-1};  // default: the config's
  std::string config;  // a modelling config (tem.yaml)
  bool keep_robot{false};
};

void AddOptions(CLI::App* app, MapArgs* a) {
  app->add_option("dataset", a->dataset,
                  "TUM RGB-D dataset folder with intrinsics.json (ours or a "
                  "real one)")
      ->required();
  app->add_option("--out", a->out, "output cloud, .pcd (binary) or .ply")
      ->required();
  app->add_option("--poses", a->poses,
                  "frame poses: truth (groundtruth.txt, default), odometry "
                  "(truth with seeded drift) or estimated (Open3D RGB-D "
                  "odometry and pose graph from the odometry's guess; needs "
                  "the colour images, `climbsim dataset --rgb`)")
      ->check(CLI::IsMember({"truth", "odometry", "estimated"}));
  app->add_option("--fusion", a->fusion,
                  "voxel (every point into a PCL voxel grid, default) or "
                  "tsdf (Open3D's TSDF volume)")
      ->check(CLI::IsMember({"tsdf", "voxel"}));
  app->add_option("--trajectory", a->trajectory,
                  "where the estimated poses go (TUM format; default "
                  "trajectory.txt in --out's folder)");
  app->add_flag("--icp", a->icp,
                "register each frame to the map so far (PCL ICP; needs "
                "--fusion voxel)");
  app->add_option("--leaf", a->leaf, "voxel size in metres (default 0.005)");
  app->add_option("--seed", a->seed, "seed of the odometry drift")
      ->check(IntegerIn(0, std::numeric_limits<long long>::max(),
                        "a non-negative integer"));
  app->add_option("--config", a->config,
                  "modelling config (YAML with a mapping: section)");
  app->add_flag("--keep-robot", a->keep_robot,
                "keep the robot's pixels (by default frames with masks drop "
                "them: robot self-filtering)");
}

// --out must be a .pcd or .ply file in an existing folder
void CheckOutput(const MapArgs& a) {
  const fs::path out(a.out);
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

// --trajectory, or trajectory.txt beside --out
fs::path TrajectoryPath(const MapArgs& a) {
  if (!a.trajectory.empty()) return a.trajectory;
  return fs::path(a.out).parent_path() / "trajectory.txt";
}

// the mapping options: the config's, then the command line's
tem::MappingOptions Options(const MapArgs& a) {
  scenarios::ModellingConfig config;
  if (!a.config.empty()) config = scenarios::LoadModellingConfig(a.config);
  tem::MappingOptions o = config.mapping;
  if (!a.poses.empty()) o.poses = tem::PoseSourceFromString(a.poses);
  if (!a.fusion.empty()) o.fusion = tem::FusionFromString(a.fusion);
  if (a.icp) o.icp = true;
  if (a.leaf >= 0 || a.leaf < -1) o.leaf = a.leaf;
  if (a.seed >= 0) o.seed = static_cast<std::uint64_t>(a.seed);
  o.Validate();
  return o;
}

// "12.3 mm" or why there is no figure
std::string Millimetres(const std::optional<double>& v,
                        const std::string& missing) {
  return v ? fmt::format("{:.2f} mm", *v * 1e3) : "none (" + missing + ")";
}

void PrintMap(const MapArgs& a, const tem::MappingOptions& o,
              const tem::MapResult& map, double seconds) {
  const tem::MappingSummary& s = map.summary;
  fmt::print(
      "map of {}: {} frames, {} points back-projected, {} after {} fusion "
      "({:g} mm voxels), {} after outlier removal, in {:.2f} s\n",
      a.dataset, s.frames, s.points_back_projected, s.points_fused,
      tem::ToString(o.fusion), o.leaf * 1e3, s.points_kept, seconds);
  const tem::TrajectoryErrors& e = s.trajectory;
  fmt::print(
      "  poses {}{}: ATE RMSE {:.2f} mm (max {:.2f} mm) after Horn's rigid "
      "alignment, as TUM's evaluate_ate\n",
      tem::ToString(o.poses), o.icp ? " + ICP" : "", e.ate_rmse * 1e3,
      e.ate_max * 1e3);
  fmt::print("  RPE per second {} ({} pairs 1 s apart); per metre {}\n",
             Millimetres(e.rpe_per_second, e.rpe_per_second_missing),
             e.rpe_second_pairs,
             e.rpe_per_metre
                 ? fmt::format("{:.2f}% of the path ({} pairs 1 m apart)",
                               *e.rpe_per_metre * 100, e.rpe_metre_pairs)
                 : "none (" + e.rpe_per_metre_missing + ")");
  if (o.icp) {
    fmt::print("  ICP converged on {} of {} frames\n", s.icp_converged,
               s.frames > 0 ? s.frames - 1 : 0);
  }
  if (o.poses == tem::PoseSource::kEstimated) {
    fmt::print(
        "  RGB-D odometry: {} registrations, {} of {} loop closures kept, "
        "tracking lost at {} frames, {} rounds of frame-to-model "
        "refinement ({} refused), in {:.2f} s\n",
        s.registrations, s.loops_kept, s.loops_tried, s.tracking_lost.size(),
        o.refinement_rounds, s.refinements_refused, s.seconds_tracking);
  }
  if (map.surface) {
    const tem::SurfaceDistances& d = *map.surface;
    fmt::print(
        "  distance to the true surfaces: median {:.2f} mm, p90 {:.2f} mm; "
        "of the {} points nearest the truss: median {}, p90 {}\n",
        d.median * 1e3, d.p90 * 1e3, d.truss_points,
        Millimetres(d.truss_median, "none"), Millimetres(d.truss_p90, "none"));
  }
}

// a dataset of ours whose robot is in the scene but has no masks: the
// robot's pixels will be fused as if they were truss
void WarnOfTheRobot(const MapArgs& a, const sensors::Dataset& dataset) {
  if (!dataset.robot_in_scene || a.keep_robot) return;
  size_t without = 0;
  for (const auto& f : dataset.frames) without += f.mask_file.empty() ? 1 : 0;
  if (without == 0) return;
  fmt::print(stderr,
             "warning: {}: {} of {} frames have no mask, and meta.json says "
             "the robot is in the scene: its pixels in them are fused as "
             "truss (write the dataset with masks, `climbsim dataset`'s "
             "default)\n",
             a.dataset, without, dataset.frames.size());
}

// frames the RGB-D odometry could not register: the map is only as good as
// the odometry there
void WarnOfTrackingLoss(const MapArgs& a, const tem::MappingSummary& s) {
  if (s.tracking_lost.empty()) return;
  std::string frames;
  for (size_t i = 0; i < s.tracking_lost.size() && i < 10; ++i)
    frames += (i ? ", " : "") + std::to_string(s.tracking_lost[i]);
  if (s.tracking_lost.size() > 10) frames += ", ...";
  fmt::print(stderr,
             "warning: {}: tracking lost at {} of {} frames ({}): they do "
             "not overlap their previous frame enough to register, so their "
             "motion is the drifting odometry's\n",
             a.dataset, s.tracking_lost.size(), s.frames, frames);
}

int RunMap(const MapArgs& a) {
  CheckOutput(a);
  const tem::MappingOptions o = Options(a);
  const sensors::Dataset dataset = scenarios::ReadMappableDataset(a.dataset);
  WarnOfTheRobot(a, dataset);
  const auto t0 = std::chrono::steady_clock::now();
  Progress progress("map:");
  const tem::MapResult map = scenarios::MapDataset(
      dataset, o, !a.keep_robot,
      [&](int done, int total) { progress.Update(done, total); });
  WarnOfTrackingLoss(a, map.summary);
  tem::WriteCloud(map.cloud, a.out);
  const fs::path trajectory = TrajectoryPath(a);
  std::vector<sensors::TimedPose> poses;
  for (size_t i = 0; i < map.summary.poses.size(); ++i)
    poses.push_back({map.summary.timestamps[i], map.summary.poses[i]});
  models::WriteFileAtomically(
      trajectory,
      sensors::TumTrajectoryText(
          poses, fmt::format("estimated pose X_WO of the optical frame "
                             "(climbsim map, poses {})",
                             tem::ToString(o.poses))));
  PrintMap(a, o, map,
           std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
               .count());
  fmt::print("wrote {} and {}\n", a.out, trajectory.string());
  return 0;
}

}  // namespace

Command AddMap(CLI::App& app) {
  auto args = std::make_shared<MapArgs>();
  CLI::App* map = app.add_subcommand(
      "map",
      "fuse a TUM RGB-D dataset (ours or a real one with intrinsics.json) "
      "into one point cloud (TSDF or voxel fusion, outlier removal) and "
      "trajectory.txt, with true, drifting or estimated poses; with the "
      "dataset's "
      "truss.json, the cloud's distance to the true surfaces");
  AddOptions(map, args.get());
  return {map, [args] { return RunMap(*args); }};
}

}  // namespace climb::cli
