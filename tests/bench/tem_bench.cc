// Truss-modelling benchmarks on a real map: exp2 scanned along its default
// orbit with Kinect v2 noise (robot pixels filtered out, as in climbsim
// run) and fused at 5 mm, ~1.2M points ("1M"), and the same map cropped to
// the truss's bounding box grown by 0.3 m ("200k"). Each iteration runs the
// initial modelling (planes, normals, cylinders) and TEM (sliding boxes,
// merging) on the same cloud; the counters give every stage's seconds and
// the cost of TEM relative to the initial modelling measured in the same
// run. The second argument turns the MLS smoothing off (0), the baseline of
// its cost. BM_Mapping fuses the scan's 30 frames (512x424) into a cloud,
// by the voxel grid (fusion 0) or the TSDF volume (1), at the true poses
// (poses 0) or at poses estimated from the images (1), with the outlier
// removal of a run or PCL's filter, with or without the estimate's
// frame-to-model refinement; the voxel grid at the true poses with
// PCL's filter (the mapper issue 18 measured) is the baseline. Its
// counters are the cloud's median and p90 distance to the true member
// surfaces (mm), the aligned ATE (mm) and the seconds of each stage.
// BM_OutlierRemoval filters the same scan's voxel-fused cloud (1.25M
// points) by PCL's StatisticalOutlierRemoval (impl 0, the baseline) and by
// mapping's own, which searches the neighbours in a grid on every core
// (impl 1); `same` is 1 when the two keep the same points.
//
//   build/tests/bench/tem_bench --benchmark_out=tem.json
//   --benchmark_out_format=json

#include <benchmark/benchmark.h>
#include <pcl/filters/statistical_outlier_removal.h>

#include <chrono>
#include <memory>
#include <vector>

#include "outliers.h"
#include "scenarios/scenario.h"
#include "sensors/renderer.h"
#include "sensors/scan.h"
#include "sim/scene.h"
#include "tem/evaluation.h"
#include "tem/mapping.h"
#include "tem/modelling.h"

namespace climb {
namespace {

struct Frame {
  models::DepthImage depth;  // robot pixels removed
  models::DepthImage full;   // with them, to register on
  models::RgbImage rgb;
  Eigen::Isometry3d X_WO;
  double timestamp;
};

struct Maps {
  tem::PointCloud full, cropped;
  double map_seconds{0};
  std::vector<Frame> frames;
  models::CameraIntrinsics K;
  models::Truss truth;
  tem::MappingOptions mapping;

  Maps() {
    const scenarios::Scenario sc = scenarios::LoadScenario(
        std::string(CLIMB_SOURCE_DIR) + "/scenarios/exp2.yaml");
    sim::World world(sim::BuildScene(sc.truss, sc.start));
    sensors::Renderer renderer(world);
    sensors::ScanOptions scan;
    scan.sensor = sc.sensor;
    scan.seed = sc.seed;
    scan.masks = true;
    scan.rgb = true;
    K = sensors::Intrinsics(sc.sensor.camera);
    truth = sc.truss;
    mapping = sc.modelling.mapping;
    tem::Mapper mapper(K, mapping);
    sensors::Scan(
        world, renderer, sc.truss, scan, [&](const sensors::ScanFrame& f) {
          models::DepthImage depth = f.depth;
          sensors::DropRobotPixels(*f.mask, &depth);
          mapper.Add(depth, f.X_WO, f.timestamp);
          frames.push_back({depth, f.depth, *f.rgb, f.X_WO, f.timestamp});
        });
    tem::MapResult map = mapper.Finish();
    full = std::move(map.cloud);
    Eigen::Vector3d lo = sc.truss.members[0].a, hi = lo;
    for (const auto& m : sc.truss.members) {
      lo = lo.cwiseMin(m.a).cwiseMin(m.b);
      hi = hi.cwiseMax(m.a).cwiseMax(m.b);
    }
    lo.array() -= 0.3;
    hi.array() += 0.3;
    for (const Eigen::Vector3f& p : full.points) {
      const Eigen::Vector3d q = p.cast<double>();
      if ((q.array() >= lo.array()).all() && (q.array() <= hi.array()).all())
        cropped.points.push_back(p);
    }
  }
};

const Maps& GetMaps() {
  static const Maps maps;
  return maps;
}

void BM_Modelling(benchmark::State& state) {
  const tem::PointCloud& cloud =
      state.range(0) == 0 ? GetMaps().cropped : GetMaps().full;
  double planes = 0, normals = 0, cylinders = 0, initial = 0, sliding = 0,
         merging = 0;
  size_t members = 0;
  // arg 2: the MLS smoothing (the default), or 0: raw points and k-NN
  // normals, the baseline it is measured against
  tem::InitialOptions options;
  if (state.range(1) == 0) options.smoothing_radius = 0;
  for (auto _ : state) {
    const tem::InitialResult r = tem::ModelInitial(cloud, options);
    const tem::TemResult t = tem::CompleteMembers(
        r.cloud, r.members, r.member_points, tem::TemOptions{}, r.normals);
    planes += r.seconds_planes;
    normals += r.seconds_normals;
    cylinders += r.seconds_cylinders;
    initial += r.seconds_total;
    sliding += t.seconds_sliding;
    merging += t.seconds_merging;
    members = t.members.size();
    benchmark::DoNotOptimize(t.members.data());
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["points"] = static_cast<double>(cloud.size());
  state.counters["members"] = static_cast<double>(members);
  state.counters["initial_s"] = initial / n;
  state.counters["planes_s"] = planes / n;
  state.counters["normals_s"] = normals / n;
  state.counters["cylinders_s"] = cylinders / n;
  state.counters["tem_s"] = (sliding + merging) / n;
  state.counters["sliding_s"] = sliding / n;
  state.counters["merging_s"] = merging / n;
  // the sliding-box stage against the initial modelling, same cloud
  state.counters["tem_over_initial"] = (sliding + merging) / initial;
}
BENCHMARK(BM_Modelling)
    ->ArgsProduct({{0, 1}, {0, 1}})
    ->ArgNames({"map", "smoothing"})  // map 0: cropped (~200k), 1: full (~1.2M)
    ->Unit(benchmark::kSecond)
    ->Iterations(3);

pcl::PointCloud<pcl::PointXYZ>::Ptr PclOutlierRemoval(
    const pcl::PointCloud<pcl::PointXYZ>::Ptr& cloud, int k, double stddev) {
  pcl::StatisticalOutlierRemoval<pcl::PointXYZ> sor;
  sor.setMeanK(k);
  sor.setStddevMulThresh(stddev);
  sor.setInputCloud(cloud);
  auto kept = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  sor.filter(*kept);
  return kept;
}

// The scan mapped as a run maps it; with `pcl_outliers`, the mapper's
// outlier removal is replaced by PCL's filter (the mapper as issue 18
// measured it), timed as the outlier stage.
tem::MapResult MapScan(const tem::MappingOptions& options, bool pcl_outliers) {
  const Maps& maps = GetMaps();
  tem::MappingOptions o = options;
  if (pcl_outliers) o.outlier_neighbours = 0;
  tem::Mapper mapper(maps.K, o);
  for (const Frame& f : maps.frames)
    mapper.Add(f.depth, f.X_WO, f.timestamp, &f.rgb, &f.full);
  tem::MapResult map = mapper.Finish();
  if (!pcl_outliers) return map;
  const auto t0 = std::chrono::steady_clock::now();
  auto cloud = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  for (const Eigen::Vector3f& p : map.cloud.points)
    cloud->push_back({p.x(), p.y(), p.z()});
  const auto kept = PclOutlierRemoval(cloud, options.outlier_neighbours,
                                      options.outlier_stddev);
  map.cloud.points.clear();
  for (const pcl::PointXYZ& p : *kept)
    map.cloud.points.push_back(p.getVector3fMap());
  map.summary.seconds_outliers =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
          .count();
  return map;
}

void BM_Mapping(benchmark::State& state) {
  const Maps& maps = GetMaps();
  tem::MappingOptions options = maps.mapping;
  options.fusion =
      state.range(0) == 0 ? tem::Fusion::kVoxel : tem::Fusion::kTsdf;
  options.poses = state.range(1) == 0 ? tem::PoseSource::kTruth
                                      : tem::PoseSource::kEstimated;
  options.refinement_rounds = static_cast<int>(state.range(3));
  options.outlier_range_aware = state.range(2) == 2;
  tem::MapResult map;
  for (auto _ : state) {
    map = MapScan(options, state.range(2) == 0);
    benchmark::DoNotOptimize(map.cloud.points.data());
  }
  const tem::SurfaceDistances d =
      tem::CloudSurfaceDistances(maps.truth, map.cloud);
  state.counters["points"] = static_cast<double>(map.cloud.size());
  state.counters["fusion_s"] = map.summary.seconds_fusion;
  state.counters["outliers_s"] = map.summary.seconds_outliers;
  state.counters["tracking_s"] = map.summary.seconds_tracking;
  state.counters["ate_mm"] = map.summary.trajectory.ate_rmse * 1e3;
  state.counters["truss_median_mm"] = d.truss_median.value_or(-1) * 1e3;
  state.counters["truss_p90_mm"] = d.truss_p90.value_or(-1) * 1e3;
}
BENCHMARK(BM_Mapping)
    ->Args({0, 0, 0, 0})  // the baseline: the voxel mapper with PCL's filter
    ->Args({0, 0, 1, 0})
    ->Args({0, 0, 2, 0})
    ->Args({1, 0, 1, 0})
    ->Args({0, 1, 1, 0})
    ->Args({0, 1, 1, 2})
    ->Args({1, 1, 1, 2})
    // fusion 0: voxel, 1: TSDF; poses 0: truth, 1: estimated; outliers 0:
    // PCL's filter, 1: the mapper's, 2: the mapper's, range aware (the
    // default); refine:
    // rounds of frame-to-model refinement with estimated poses
    ->ArgNames({"fusion", "poses", "outliers", "refine"})
    ->Unit(benchmark::kSecond)
    ->Iterations(2);

// the scan's voxel-fused cloud before outlier removal
const pcl::PointCloud<pcl::PointXYZ>::Ptr& FusedCloud() {
  static const auto cloud = [] {
    const Maps& maps = GetMaps();
    tem::MappingOptions options = maps.mapping;
    options.outlier_neighbours = 0;
    tem::Mapper mapper(maps.K, options);
    for (const Frame& f : maps.frames) mapper.Add(f.depth, f.X_WO, f.timestamp);
    const tem::MapResult map = mapper.Finish();
    auto pcl_cloud = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
    for (const Eigen::Vector3f& p : map.cloud.points)
      pcl_cloud->push_back({p.x(), p.y(), p.z()});
    return pcl_cloud;
  }();
  return cloud;
}

void BM_OutlierRemoval(benchmark::State& state) {
  const auto& cloud = FusedCloud();
  const tem::MappingOptions& o = GetMaps().mapping;
  std::vector<Eigen::Vector3f> points, kept;
  for (const pcl::PointXYZ& p : *cloud) points.push_back(p.getVector3fMap());
  for (auto _ : state) {
    if (state.range(0) == 0) {
      const auto pcl_kept =
          PclOutlierRemoval(cloud, o.outlier_neighbours, o.outlier_stddev);
      kept.clear();
      for (const pcl::PointXYZ& p : *pcl_kept)
        kept.push_back(p.getVector3fMap());
    } else {
      kept = tem::internal::RemoveStatisticalOutliers(
          points, o.outlier_neighbours, o.outlier_stddev, o.leaf);
    }
    benchmark::DoNotOptimize(kept.data());
  }
  const auto reference =
      PclOutlierRemoval(cloud, o.outlier_neighbours, o.outlier_stddev);
  bool same = reference->size() == kept.size();
  for (size_t i = 0; same && i < kept.size(); ++i)
    same = (*reference)[i].getVector3fMap() == kept[i];
  state.counters["points_in"] = static_cast<double>(cloud->size());
  state.counters["points_kept"] = static_cast<double>(kept.size());
  state.counters["same"] = same ? 1 : 0;
}
BENCHMARK(BM_OutlierRemoval)
    ->Arg(0)  // the baseline: PCL's filter
    ->Arg(1)
    ->ArgName("impl")
    ->Unit(benchmark::kSecond)
    ->Iterations(2);

}  // namespace
}  // namespace climb

BENCHMARK_MAIN();
