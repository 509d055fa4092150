// Mapping: depth frames → one world cloud. The poses are the truth, the
// drifting odometry (optionally corrected by PCL's GICP) or estimated from
// the images (rgbd_odometry.h); the fusion is PCL's voxel grid or the TSDF
// volume (tsdf.h); statistical outlier removal (outliers.h: PCL's filter,
// its neighbour searches in a grid on every core) filters the result.
#include "tem/mapping.h"

#include <fmt/format.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/registration/gicp.h>

#include <algorithm>
#include <chrono>
#include <climits>
#include <cmath>
#include <random>
#include <stdexcept>

#include "outliers.h"
#include "pcl_conversions.h"
#include "rgbd_odometry.h"
#include "tsdf.h"
#include "voxel.h"

namespace climb::tem {
namespace internal {

pcl::PointCloud<pcl::PointXYZ>::Ptr VoxelDownsample(
    const pcl::PointCloud<pcl::PointXYZ>& cloud, double leaf) {
  auto out = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  if (cloud.empty()) return out;
  Eigen::Array3f lo = cloud.points[0].getArray3fMap(), hi = lo;
  for (const auto& p : cloud.points) {
    lo = lo.min(p.getArray3fMap());
    hi = hi.max(p.getArray3fMap());
  }
  const Eigen::Array3d cells = ((hi - lo).cast<double>() / leaf).floor() + 2.0;
  // VoxelGrid refuses grids of more than INT_MAX cells; keep a margin
  const double limit = 0.5 * static_cast<double>(INT_MAX);
  const double per_x = cells.y() * cells.z();
  const auto filter = [leaf](const pcl::PointCloud<pcl::PointXYZ>::Ptr& in,
                             pcl::PointCloud<pcl::PointXYZ>& result) {
    pcl::VoxelGrid<pcl::PointXYZ> grid;
    const float l = static_cast<float>(leaf);
    grid.setLeafSize(l, l, l);
    grid.setInputCloud(in);
    grid.filter(result);
  };
  if (cells.x() * per_x <= limit) {
    filter(pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>(cloud), *out);
    return out;
  }
  // slabs of whole cells along x (VoxelGrid's cell index is floor(x/leaf))
  const double slab_cells = std::max(1.0, std::floor(limit / per_x));
  const double slab = slab_cells * leaf;
  const double x0 = std::floor(lo.x() / leaf) * leaf;
  const size_t slabs = static_cast<size_t>((hi.x() - x0) / slab) + 1;
  std::vector<pcl::PointCloud<pcl::PointXYZ>::Ptr> parts(slabs);
  for (auto& part : parts) {
    part = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  }
  for (const auto& p : cloud.points) {
    const size_t k = std::min(
        slabs - 1, static_cast<size_t>(std::max(0.0, (p.x - x0) / slab)));
    parts[k]->push_back(p);
  }
  for (const auto& part : parts) {
    if (part->empty()) continue;
    pcl::PointCloud<pcl::PointXYZ> filtered;
    filter(part, filtered);
    *out += filtered;
  }
  return out;
}

}  // namespace internal

namespace {

using Clock = std::chrono::steady_clock;
using PclCloud = pcl::PointCloud<pcl::PointXYZ>;

double Seconds(Clock::time_point since) {
  return std::chrono::duration<double>(Clock::now() - since).count();
}

// the pixels of `depth` within [lo, hi] (m)
size_t InRange(const models::DepthImage& depth, double lo, double hi) {
  size_t n = 0;
  for (float z : depth.depth) n += z >= lo && z <= hi ? 1 : 0;
  return n;
}

// the accumulated map is re-fused when it grows past this many points
constexpr size_t kRefuseAt = 4'000'000;

// a registration that disagrees with its guess by more than this has
// converged elsewhere (a frame-to-frame step of the odometry errs by
// millimetres)
constexpr double kGateMetres = 0.05;
constexpr double kGateRadians = 0.05;

double Angle(const Eigen::Matrix3d& R) { return Eigen::AngleAxisd(R).angle(); }

bool Agrees(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  const Eigen::Isometry3d d = a.inverse() * b;
  return d.translation().norm() <= kGateMetres &&
         Angle(d.linear()) <= kGateRadians;
}

}  // namespace

std::vector<Eigen::Vector3f> BackProject(const models::DepthImage& depth,
                                         const models::CameraIntrinsics& K,
                                         const Eigen::Isometry3d& X_WO,
                                         double min_range, double max_range) {
  std::vector<Eigen::Vector3f> out;
  out.reserve(depth.ValidCount());
  const Eigen::Matrix3f R = X_WO.linear().cast<float>();
  const Eigen::Vector3f t = X_WO.translation().cast<float>();
  const float inv_fx = static_cast<float>(1.0 / K.fx);
  const float inv_fy = static_cast<float>(1.0 / K.fy);
  const float cx = static_cast<float>(K.cx), cy = static_cast<float>(K.cy);
  for (int v = 0; v < depth.height; ++v) {
    for (int u = 0; u < depth.width; ++u) {
      const float z = depth.at(u, v);
      if (!(z > 0) || z < min_range || z > max_range) continue;
      const Eigen::Vector3f p_OQ((u - cx) * inv_fx * z, (v - cy) * inv_fy * z,
                                 z);
      out.push_back(R * p_OQ + t);
    }
  }
  return out;
}

struct Mapper::Impl {
  models::CameraIntrinsics K;
  MappingOptions options;
  std::mt19937_64 rng;
  PclCloud::Ptr map = pcl::make_shared<PclCloud>();      // fused at leaf
  PclCloud::Ptr icp_map = pcl::make_shared<PclCloud>();  // at icp_leaf
  std::unique_ptr<internal::TsdfVolume> tsdf;            // TSDF fusion
  // estimated poses: the frames (fused at Finish) and the pose graph
  std::unique_ptr<internal::RgbdFrames> rgbd;
  std::vector<models::DepthImage> depths;
  std::vector<internal::PoseGraphEdge> edges;
  std::vector<Eigen::Isometry3d> truth, estimate;
  Eigen::Isometry3d odometry_step = Eigen::Isometry3d::Identity();
  MappingSummary summary;
  bool finished{false};

  void FuseVoxels(const models::DepthImage& depth, Eigen::Isometry3d* X_WO);
  void Fuse(const models::DepthImage& depth, Eigen::Isometry3d* X_WO);
  void Track(const models::DepthImage& depth, const models::RgbImage& rgb,
             Eigen::Isometry3d* X_WO);
  bool AddEdge(size_t source, size_t target, const Eigen::Isometry3d& guess,
               bool loop);
  void OptimiseAndFuse();

  // one frame-to-frame motion with the drift's random error applied
  Eigen::Isometry3d DriftingStep(const Eigen::Isometry3d& delta) {
    const double metres = delta.translation().norm();
    const double radians = Eigen::AngleAxisd(delta.linear()).angle();
    const double sigma_t = options.drift.translation_per_metre * metres;
    const double sigma_r = options.drift.rotation_per_metre * metres +
                           options.drift.rotation_per_radian * radians;
    std::normal_distribution<double> unit(0.0, 1.0);
    Eigen::Vector3d dt, dr;
    for (int i = 0; i < 3; ++i) dt[i] = sigma_t * unit(rng);
    for (int i = 0; i < 3; ++i) dr[i] = sigma_r * unit(rng);
    Eigen::Isometry3d error = Eigen::Isometry3d::Identity();
    if (dr.norm() > 0) {
      error.linear() = Eigen::AngleAxisd(dr.norm(), dr.normalized()).matrix();
    }
    error.translation() = dt;
    return delta * error;
  }
};

Mapper::Mapper(const models::CameraIntrinsics& K, const MappingOptions& options)
    : impl_(std::make_unique<Impl>()) {
  K.Validate();
  options.Validate();
  impl_->K = K;
  impl_->options = options;
  impl_->rng.seed(options.seed);
  if (options.fusion == Fusion::kTsdf) {
    internal::TsdfOptions t;
    t.voxel = options.leaf;
    t.truncation = options.tsdf_truncation;
    t.min_range = options.min_range;
    t.max_range = options.max_range;
    impl_->tsdf = std::make_unique<internal::TsdfVolume>(K, t);
  }
  if (options.poses == PoseSource::kEstimated) {
    internal::RgbdOdometryOptions r;
    r.depth_diff_max = options.odometry_depth_diff;
    r.min_range = options.min_range;
    r.max_range = options.max_range;
    impl_->rgbd = std::make_unique<internal::RgbdFrames>(K, r);
  }
}

Mapper::~Mapper() = default;

// the voxel fusion of one frame: back-projection, the optional ICP against
// the map so far (which corrects *X_WO), the frame's voxel grid
void Mapper::Impl::FuseVoxels(const models::DepthImage& depth,
                              Eigen::Isometry3d* X_WO) {
  const MappingOptions& o = options;
  auto t0 = Clock::now();
  std::vector<Eigen::Vector3f> points =
      BackProject(depth, K, *X_WO, o.min_range, o.max_range);
  summary.points_back_projected += points.size();
  summary.seconds_back_projection += Seconds(t0);

  PclCloud::Ptr frame = internal::ToPcl(points);
  if (o.icp && !icp_map->empty() && !frame->empty()) {
    t0 = Clock::now();
    PclCloud::Ptr source = internal::VoxelDownsample(*frame, o.icp_leaf);
    // generalized ICP: the ground dominates every frame and constrains only
    // its normal; GICP's plane-to-plane covariances let the truss fix the rest
    pcl::GeneralizedIterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> icp;
    icp.setMaxCorrespondenceDistance(o.icp_max_distance);
    icp.setMaximumIterations(o.icp_iterations);
    icp.setTransformationEpsilon(1e-10);
    icp.setInputSource(source);
    icp.setInputTarget(icp_map);
    PclCloud aligned;
    icp.align(aligned);
    if (icp.hasConverged()) {
      Eigen::Isometry3d correction(icp.getFinalTransformation().cast<double>());
      // re-orthonormalise the float rotation
      correction.linear() =
          Eigen::Quaterniond(correction.linear()).normalized().matrix();
      *X_WO = correction * *X_WO;
      const Eigen::Matrix3f R = correction.linear().cast<float>();
      const Eigen::Vector3f t = correction.translation().cast<float>();
      for (auto& p : frame->points) {
        p.getVector3fMap() = R * p.getVector3fMap() + t;
      }
      ++summary.icp_converged;
    }
    summary.seconds_icp += Seconds(t0);
  }
  t0 = Clock::now();
  PclCloud::Ptr fused = internal::VoxelDownsample(*frame, o.leaf);
  *map += *fused;
  if (map->size() > kRefuseAt) map = internal::VoxelDownsample(*map, o.leaf);
  summary.seconds_fusion += Seconds(t0);
  if (o.icp) {
    t0 = Clock::now();
    *icp_map += *internal::VoxelDownsample(*fused, o.icp_leaf);
    icp_map = internal::VoxelDownsample(*icp_map, o.icp_leaf);
    summary.seconds_icp += Seconds(t0);
  }
}

// one frame into the map at *X_WO (which the voxel fusion's ICP corrects)
void Mapper::Impl::Fuse(const models::DepthImage& depth,
                        Eigen::Isometry3d* X_WO) {
  if (options.fusion == Fusion::kVoxel) {
    FuseVoxels(depth, X_WO);
    return;
  }
  summary.points_back_projected +=
      InRange(depth, options.min_range, options.max_range);
  const auto t0 = Clock::now();
  tsdf->Integrate(depth, *X_WO);
  summary.seconds_fusion += Seconds(t0);
}

// registers frame `source` to `target` from `guess` and adds the edge when
// the registration converged near the guess
bool Mapper::Impl::AddEdge(size_t source, size_t target,
                           const Eigen::Isometry3d& guess, bool loop) {
  const auto r = rgbd->Register(source, target, guess);
  if (!r || !Agrees(guess, r->T)) return false;
  edges.push_back({source, target, r->T, r->information, loop});
  ++summary.registrations;
  return true;
}

// the estimated pose of a new frame: registered to the previous one from
// the odometry's guess *X_WO, then to the rest of the window and, at a
// keyframe, to the earlier keyframes in view
void Mapper::Impl::Track(const models::DepthImage& depth,
                         const models::RgbImage& rgb, Eigen::Isometry3d* X_WO) {
  const auto t0 = Clock::now();
  const size_t i = rgbd->Add(depth, rgb);
  if (i > 0) {
    const Eigen::Isometry3d odometry = estimate[i - 1].inverse() * *X_WO;
    if (AddEdge(i, i - 1, odometry, false)) {
      *X_WO = estimate[i - 1] * edges.back().T;
    } else {
      // tracking lost: the odometry's motion, weakly, keeps the graph whole
      summary.tracking_lost.push_back(i);
      edges.push_back(
          {i, i - 1, odometry, Eigen::Matrix<double, 6, 6>::Identity(), false});
    }
  }
  const size_t window = static_cast<size_t>(options.odometry_window);
  for (size_t k = 2; k <= window && k <= i; ++k)
    AddEdge(i, i - k, estimate[i - k].inverse() * *X_WO, false);
  const size_t every = static_cast<size_t>(options.keyframe_interval);
  if (i % every == 0 && options.loop_distance > 0) {
    for (size_t j = 0; j + window < i; j += every) {
      const Eigen::Isometry3d guess = estimate[j].inverse() * *X_WO;
      if (guess.translation().norm() > options.loop_distance ||
          Angle(guess.linear()) > options.loop_angle)
        continue;
      ++summary.loops_tried;
      AddEdge(i, j, guess, true);
    }
  }
  summary.seconds_tracking += Seconds(t0);
}

void Mapper::Add(const models::DepthImage& depth,
                 const Eigen::Isometry3d& X_WO_true, double timestamp,
                 const models::RgbImage* rgb,
                 const models::DepthImage* registration) {
  Impl& s = *impl_;
  if (s.finished) throw std::logic_error("Mapper::Add after Finish");
  for (const models::DepthImage* d : {&depth, registration}) {
    if (d && (d->width != s.K.width || d->height != s.K.height)) {
      throw std::invalid_argument(fmt::format(
          "depth frame {} is {}x{} but the intrinsics are {}x{}",
          s.summary.frames, d->width, d->height, s.K.width, s.K.height));
    }
  }
  const MappingOptions& o = s.options;
  if (o.poses == PoseSource::kEstimated &&
      (!rgb || rgb->width != depth.width || rgb->height != depth.height)) {
    throw std::invalid_argument(fmt::format(
        "frame {}: estimated poses need a colour image of the depth's size "
        "({}x{}) with every frame; {}",
        s.summary.frames, depth.width, depth.height,
        rgb ? fmt::format("this one is {}x{}", rgb->width, rgb->height)
            : "this one has none"));
  }
  // the pose: the truth, or odometry (from the previous estimate, the true
  // motion with drift), which estimated poses start from
  Eigen::Isometry3d X_WO = X_WO_true;
  if (o.poses != PoseSource::kTruth && !s.truth.empty()) {
    const Eigen::Isometry3d delta = s.truth.back().inverse() * X_WO_true;
    X_WO = s.estimate.back() * s.DriftingStep(delta);
  }
  if (o.poses == PoseSource::kEstimated) {
    s.Track(registration ? *registration : depth, *rgb, &X_WO);
    s.depths.push_back(depth);
  } else {
    s.Fuse(depth, &X_WO);
  }
  s.truth.push_back(X_WO_true);
  s.estimate.push_back(X_WO);
  s.summary.timestamps.push_back(timestamp);
  ++s.summary.frames;
}

// estimated poses: the pose graph optimised, then every frame fused at its
// optimised pose
void Mapper::Impl::OptimiseAndFuse() {
  const auto t0 = Clock::now();
  if (!edges.empty()) {
    const internal::PoseGraphResult graph =
        internal::OptimisePoseGraph(estimate, edges, kGateMetres);
    estimate = graph.poses;
    summary.loops_kept = graph.uncertain_kept;
  }
  if (options.refinement_rounds > 0) {
    std::vector<std::vector<Eigen::Vector3f>> frames;
    for (const models::DepthImage& depth : depths) {
      frames.push_back(BackProject(depth, K, Eigen::Isometry3d::Identity(),
                                   options.min_range, options.max_range));
    }
    internal::ModelRefinementOptions r;
    r.rounds = options.refinement_rounds;
    r.leaf = options.refinement_leaf;
    r.max_distance = options.refinement_distance;
    const internal::ModelRefinementResult refined =
        internal::RefineAgainstModel(frames, estimate, r);
    estimate = refined.poses;
    summary.refinements_refused = refined.refused;
  }
  summary.seconds_tracking += Seconds(t0);
  for (size_t i = 0; i < depths.size(); ++i) {
    Fuse(depths[i], &estimate[i]);
    depths[i] = models::DepthImage();
  }
}

MapResult Mapper::Finish() {
  Impl& s = *impl_;
  if (s.finished) throw std::logic_error("Mapper::Finish called twice");
  s.finished = true;
  const MappingOptions& o = s.options;
  if (o.poses == PoseSource::kEstimated) s.OptimiseAndFuse();
  MapResult result;
  result.summary = s.summary;
  MappingSummary& summary = result.summary;

  auto t0 = Clock::now();
  PclCloud::Ptr map;
  if (o.fusion == Fusion::kTsdf) {
    map = internal::ToPcl(s.tsdf->ExtractPoints());
  } else {
    map = internal::VoxelDownsample(*s.map, o.leaf);
  }
  summary.points_fused = map->size();
  summary.seconds_fusion += Seconds(t0);

  t0 = Clock::now();
  result.cloud.points = internal::FromPcl(*map);
  if (o.outlier_neighbours > 0 &&
      map->size() > static_cast<size_t>(o.outlier_neighbours)) {
    std::vector<float> relative;
    if (o.outlier_range_aware) {
      relative = internal::RelativeSpacing(result.cloud.points, s.K, s.estimate,
                                           o.leaf, o.min_range, o.max_range);
    }
    result.cloud.points = internal::RemoveStatisticalOutliers(
        result.cloud.points, o.outlier_neighbours, o.outlier_stddev, o.leaf,
        o.outlier_range_aware ? &relative : nullptr);
  }
  summary.points_kept = result.cloud.points.size();
  summary.seconds_outliers = Seconds(t0);

  summary.poses = s.estimate;
  if (!s.truth.empty()) {
    summary.trajectory =
        CompareTrajectories(summary.timestamps, s.estimate, s.truth);
  }
  return result;
}

}  // namespace climb::tem
