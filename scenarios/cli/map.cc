// climbsim map: a TUM RGB-D dataset fused into one point cloud.

#include <fmt/format.h>

#include <chrono>
#include <limits>
#include <memory>

#include "command.h"
#include "common.h"
#include "scenarios/stages.h"

namespace climb::cli {
namespace {

namespace fs = std::filesystem;

struct MapArgs {
  std::string dataset;
  std::string out;
  std::string poses;  // default: the config's (truth)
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

// the mapping options: the config's, then the command line's
tem::MappingOptions Options(const MapArgs& a) {
  scenarios::ModellingConfig config;
  if (!a.config.empty()) config = scenarios::LoadModellingConfig(a.config);
  tem::MappingOptions o = config.mapping;
  if (!a.poses.empty()) o.poses = tem::PoseSourceFromString(a.poses);
  if (a.icp) o.icp = true;
  if (a.leaf >= 0 || a.leaf < -1) o.leaf = a.leaf;
  if (a.seed >= 0) o.seed = static_cast<std::uint64_t>(a.seed);
  o.Validate();
  return o;
}

void PrintMap(const MapArgs& a, const tem::MappingOptions& o,
              const tem::MappingSummary& s, double seconds) {
  fmt::print(
      "map of {}: {} frames, {} points back-projected, {} after the {:g} mm "
      "voxel grid, {} after outlier removal, in {:.2f} s\n",
      a.dataset, s.frames, s.points_back_projected, s.points_fused,
      o.leaf * 1e3, s.points_kept, seconds);
  fmt::print("  poses {}{}; trajectory error (ATE RMSE) {}\n",
             tem::ToString(o.poses), o.icp ? " + ICP" : "",
             s.ate_rmse ? fmt::format("{:.1f} mm (max {:.1f} mm)",
                                      *s.ate_rmse * 1e3, *s.ate_max * 1e3)
                        : std::string("unknown"));
  if (o.icp) {
    fmt::print("  ICP converged on {} of {} frames\n", s.icp_converged,
               s.frames > 0 ? s.frames - 1 : 0);
  }
}

int RunMap(const MapArgs& a) {
  CheckOutput(a);
  const tem::MappingOptions o = Options(a);
  if (!fs::is_directory(a.dataset)) {
    throw UsageError(fmt::format("dataset '{}' is not a folder", a.dataset));
  }
  const sensors::Dataset dataset = sensors::ReadDataset(a.dataset);
  if (dataset.frames.empty()) {
    throw UsageError(fmt::format("{}: depth.txt lists no frames", a.dataset));
  }
  const auto t0 = std::chrono::steady_clock::now();
  Progress progress("map:");
  const tem::MapResult map = scenarios::MapDataset(
      dataset, o, !a.keep_robot,
      [&](int done, int total) { progress.Update(done, total); });
  tem::WriteCloud(map.cloud, a.out);
  PrintMap(a, o, map.summary,
           std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
               .count());
  fmt::print("wrote {}\n", a.out);
  return 0;
}

}  // namespace

Command AddMap(CLI::App& app) {
  auto args = std::make_shared<MapArgs>();
  CLI::App* map = app.add_subcommand(
      "map",
      "fuse a TUM RGB-D dataset (ours or a real one with intrinsics.json) "
      "into one point cloud: back-projection, voxel grid, outlier removal, "
      "optional drifting odometry + ICP");
  AddOptions(map, args.get());
  return {map, [args] { return RunMap(*args); }};
}

}  // namespace climb::cli
