// RgbdFrames and OptimisePoseGraph on Open3D 0.16's legacy pipelines. Its
// depth-only odometry (the hybrid term on a uniform intensity image) was
// tried on our Kinect-noise scans and lost the trajectory by ~0.1 m: the
// photometric term on the rendered texture is what constrains the motion.
#include "rgbd_odometry.h"

#include <open3d/camera/PinholeCameraIntrinsic.h>
#include <open3d/geometry/Image.h>
#include <open3d/geometry/KDTreeSearchParam.h>
#include <open3d/geometry/PointCloud.h>
#include <open3d/geometry/RGBDImage.h>
#include <open3d/pipelines/odometry/Odometry.h>
#include <open3d/pipelines/registration/GlobalOptimization.h>
#include <open3d/pipelines/registration/PoseGraph.h>
#include <open3d/pipelines/registration/Registration.h>
#include <open3d/pipelines/registration/TransformationEstimation.h>

#include <stdexcept>

namespace climb::tem::internal {

namespace odometry = open3d::pipelines::odometry;
namespace registration = open3d::pipelines::registration;

namespace {

// Open3D's 4×4 transform with its rotation re-orthonormalised. Open3D
// composes its updates onto the guess, and Isometry3d's inverse is the
// transpose, so an orthonormality error would grow with every frame
// chained: it doubled per frame on a 30-frame scan and lost the track.
Eigen::Isometry3d Rigid(const Eigen::Matrix4d& T) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::Quaterniond(Eigen::Matrix3d(T.block<3, 3>(0, 0)))
                   .normalized()
                   .toRotationMatrix();
  X.translation() = T.block<3, 1>(0, 3);
  return X;
}

}  // namespace

struct RgbdFrames::Impl {
  models::CameraIntrinsics intrinsics;
  open3d::camera::PinholeCameraIntrinsic K;
  RgbdOdometryOptions options;
  std::vector<open3d::geometry::RGBDImage> frames;
};

RgbdFrames::RgbdFrames(const models::CameraIntrinsics& K,
                       const RgbdOdometryOptions& options)
    : impl_(std::make_unique<Impl>()) {
  impl_->intrinsics = K;
  impl_->K = open3d::camera::PinholeCameraIntrinsic(K.width, K.height, K.fx,
                                                    K.fy, K.cx, K.cy);
  impl_->options = options;
}

RgbdFrames::~RgbdFrames() = default;

size_t RgbdFrames::size() const { return impl_->frames.size(); }

size_t RgbdFrames::Add(const models::DepthImage& depth,
                       const models::RgbImage& rgb) {
  const Impl& s = *impl_;
  const int w = s.intrinsics.width, h = s.intrinsics.height;
  if (depth.width != w || depth.height != h || rgb.width != w ||
      rgb.height != h || rgb.rgb.size() != size_t(3) * w * h) {
    throw std::invalid_argument(
        "RgbdFrames::Add: the depth and colour images must match the "
        "intrinsics' size");
  }
  // what Open3D's CreateFromColorAndDepth makes: intensity in [0, 1] from
  // ITU-R BT.601 luma, depth in metres with 0 outside the range limits
  open3d::geometry::Image intensity, z;
  intensity.Prepare(w, h, 1, 4);
  z.Prepare(w, h, 1, 4);
  float* grey = intensity.PointerAs<float>();
  float* d = z.PointerAs<float>();
  const double lo = s.options.min_range, hi = s.options.max_range;
  for (size_t i = 0; i < depth.depth.size(); ++i) {
    const std::uint8_t* c = &rgb.rgb[3 * i];
    grey[i] = (0.299f * c[0] + 0.587f * c[1] + 0.114f * c[2]) / 255.0f;
    const float zi = depth.depth[i];
    d[i] = zi >= lo && zi <= hi ? zi : 0.0f;
  }
  impl_->frames.emplace_back(intensity, z);
  return impl_->frames.size() - 1;
}

std::optional<Registration> RgbdFrames::Register(
    size_t source, size_t target, const Eigen::Isometry3d& guess) const {
  const Impl& s = *impl_;
  const RgbdOdometryOptions& o = s.options;
  const odometry::OdometryOption option(o.iterations, o.depth_diff_max,
                                        o.min_range, o.max_range);
  const auto [ok, T, information] = odometry::ComputeRGBDOdometry(
      s.frames.at(source), s.frames.at(target), s.K, guess.matrix(),
      odometry::RGBDOdometryJacobianFromHybridTerm(), option);
  // Open3D reports success even when nothing corresponds (T is then the
  // guess); its information matrix is Σ over the correspondences of
  // [−[p]× | I]ᵀ[−[p]× | I], so its translation block's diagonal counts them
  const double correspondences = information(3, 3);
  const double pixels = double(s.intrinsics.width) * s.intrinsics.height;
  if (!ok || correspondences < o.min_overlap * pixels) return std::nullopt;
  Registration r;
  r.T = Rigid(T);
  r.information = information;
  return r;
}

PoseGraphResult OptimisePoseGraph(const std::vector<Eigen::Isometry3d>& poses,
                                  const std::vector<PoseGraphEdge>& edges,
                                  double max_correspondence_distance) {
  registration::PoseGraph graph;
  for (const Eigen::Isometry3d& X : poses)
    graph.nodes_.emplace_back(X.matrix());
  for (const PoseGraphEdge& e : edges) {
    graph.edges_.emplace_back(static_cast<int>(e.source),
                              static_cast<int>(e.target), e.T.matrix(),
                              e.information, e.uncertain);
  }
  // Choi et al.'s defaults (prune below 0.25, loop closures weighted as
  // odometry), the first node held where it is
  const registration::GlobalOptimizationOption option(
      max_correspondence_distance, 0.25, 1.0, 0);
  registration::GlobalOptimization(
      graph, registration::GlobalOptimizationLevenbergMarquardt(),
      registration::GlobalOptimizationConvergenceCriteria(), option);
  PoseGraphResult result;
  for (const auto& node : graph.nodes_)
    result.poses.push_back(Rigid(node.pose_));
  for (const auto& edge : graph.edges_)
    result.uncertain_kept += edge.uncertain_ ? 1 : 0;
  return result;
}

namespace {

// `points` (in a frame's optical frame) registered point to plane to
// `model` from the pose X_WO; empty when nothing corresponds or the result
// moved farther from X_WO than the options allow
std::optional<Eigen::Isometry3d> RegisterToModel(
    const std::vector<Eigen::Vector3d>& points,
    const open3d::geometry::PointCloud& model, const Eigen::Isometry3d& X_WO,
    const ModelRefinementOptions& o) {
  if (model.IsEmpty() || points.empty()) return std::nullopt;
  open3d::geometry::PointCloud source;
  source.points_ = points;
  const auto icp = registration::RegistrationICP(
      source, model, o.max_distance, X_WO.matrix(),
      registration::TransformationEstimationPointToPlane(),
      registration::ICPConvergenceCriteria(1e-6, 1e-6, o.iterations));
  const Eigen::Isometry3d X = Rigid(icp.transformation_);
  const Eigen::Isometry3d d = X_WO.inverse() * X;
  if (icp.fitness_ <= 0 || d.translation().norm() > o.max_distance ||
      Eigen::AngleAxisd(d.linear()).angle() > o.max_distance) {
    return std::nullopt;
  }
  return X;
}

}  // namespace

ModelRefinementResult RefineAgainstModel(
    const std::vector<std::vector<Eigen::Vector3f>>& frames,
    const std::vector<Eigen::Isometry3d>& poses,
    const ModelRefinementOptions& options) {
  if (frames.size() != poses.size()) {
    throw std::invalid_argument(
        "RefineAgainstModel: one pose is needed for every frame");
  }
  const ModelRefinementOptions& o = options;
  // each frame downsampled once, in its optical frame
  std::vector<std::vector<Eigen::Vector3d>> sources;
  for (const std::vector<Eigen::Vector3f>& frame : frames) {
    open3d::geometry::PointCloud cloud;
    cloud.points_.reserve(frame.size());
    for (const Eigen::Vector3f& p : frame)
      cloud.points_.push_back(p.cast<double>());
    sources.push_back(cloud.VoxelDownSample(o.leaf)->points_);
  }
  ModelRefinementResult result{poses, 0};
  for (int round = 0; round < o.rounds && !frames.empty(); ++round) {
    // two models, of the even and of the odd frames: each frame registers
    // to the other's, as a frame's own points would hold it where it is
    std::shared_ptr<open3d::geometry::PointCloud> models[2];
    for (size_t parity = 0; parity < 2; ++parity) {
      open3d::geometry::PointCloud all;
      for (size_t i = parity; i < sources.size(); i += 2) {
        for (const Eigen::Vector3d& p : sources[i])
          all.points_.push_back(result.poses[i] * p);
      }
      models[parity] = all.VoxelDownSample(o.leaf);
      models[parity]->EstimateNormals(
          open3d::geometry::KDTreeSearchParamHybrid(3 * o.leaf, 20));
    }
    std::vector<Eigen::Isometry3d> next = result.poses;
    for (size_t i = 0; i < sources.size(); ++i) {
      const std::optional<Eigen::Isometry3d> X =
          RegisterToModel(sources[i], *models[1 - i % 2], result.poses[i], o);
      if (X) {
        next[i] = *X;
      } else {
        ++result.refused;
      }
    }
    // the first frame keeps its place
    const Eigen::Isometry3d gauge = result.poses[0] * next[0].inverse();
    for (size_t i = 0; i < next.size(); ++i) result.poses[i] = gauge * next[i];
  }
  return result;
}

}  // namespace climb::tem::internal
