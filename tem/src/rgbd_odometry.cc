// RgbdFrames and OptimisePoseGraph on Open3D 0.16's legacy pipelines. Its
// depth-only odometry (the hybrid term on a uniform intensity image) was
// tried on our Kinect-noise scans and lost the trajectory by ~0.1 m: the
// photometric term on the rendered texture is what constrains the motion.
#include "rgbd_odometry.h"

#include <open3d/camera/PinholeCameraIntrinsic.h>
#include <open3d/geometry/Image.h>
#include <open3d/geometry/RGBDImage.h>
#include <open3d/pipelines/odometry/Odometry.h>
#include <open3d/pipelines/registration/GlobalOptimization.h>
#include <open3d/pipelines/registration/PoseGraph.h>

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

}  // namespace climb::tem::internal
