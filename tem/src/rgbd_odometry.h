// Poses estimated from the images: RGB-D odometry between frames (Open3D's
// ComputeRGBDOdometry, Steinbrücker's photometric term with Park's depth
// term) and a pose graph over the frames optimised globally (Open3D's
// GlobalOptimization, Choi et al.'s line process for uncertain edges). This
// header speaks Eigen and models types: Open3D stays inside
// rgbd_odometry.cc.
#pragma once

#include <Eigen/Geometry>
#include <memory>
#include <optional>
#include <vector>

#include "models/camera.h"

namespace climb::tem::internal {

struct RgbdOdometryOptions {
  /// Gauss-Newton iterations per pyramid level, coarsest first
  std::vector<int> iterations{20, 10, 5};
  /// pixels whose depths differ by more than this (m) do not correspond
  double depth_diff_max{0.02};
  double min_range{0.5};  // depth kept in [min_range, max_range] (m)
  double max_range{4.5};
  /// a registration needs this share of the image's pixels to correspond
  double min_overlap{0.05};
};

/// One registration: T maps the source frame's optical coordinates into the
/// target's (X_WO_target · T = X_WO_source), with its information matrix
/// (rotation first, then translation, as Open3D orders it).
struct Registration {
  Eigen::Isometry3d T;
  Eigen::Matrix<double, 6, 6> information;
};

/// The frames of one sequence, kept as Open3D's intensity and depth images
/// so each is converted once however often it is registered.
class RgbdFrames {
 public:
  RgbdFrames(const models::CameraIntrinsics& K,
             const RgbdOdometryOptions& options);
  ~RgbdFrames();
  RgbdFrames(const RgbdFrames&) = delete;
  RgbdFrames& operator=(const RgbdFrames&) = delete;

  /// Adds a frame (sizes must match the intrinsics); returns its index.
  size_t Add(const models::DepthImage& depth, const models::RgbImage& rgb);
  size_t size() const;
  /// Registers frame `source` to frame `target` starting from `guess` (T as
  /// in Registration). Empty when Open3D fails or fewer than min_overlap
  /// of the pixels correspond.
  std::optional<Registration> Register(size_t source, size_t target,
                                       const Eigen::Isometry3d& guess) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// An edge of the pose graph: `T` (source into target, as Registration).
/// Uncertain edges (loop closures) may be pruned by the optimisation.
struct PoseGraphEdge {
  size_t source{0};
  size_t target{0};
  Eigen::Isometry3d T;
  Eigen::Matrix<double, 6, 6> information;
  bool uncertain{false};
};

struct PoseGraphResult {
  std::vector<Eigen::Isometry3d> poses;  // X_WO of every node
  size_t uncertain_kept{0};              // uncertain edges the graph kept
};

/// Optimises the node poses X_WO (node 0 held fixed) against the edges with
/// Levenberg-Marquardt; uncertain edges whose line-process weight falls
/// below 0.25 are pruned and the graph is optimised again.
PoseGraphResult OptimisePoseGraph(const std::vector<Eigen::Isometry3d>& poses,
                                  const std::vector<PoseGraphEdge>& edges,
                                  double max_correspondence_distance);

struct ModelRefinementOptions {
  int rounds{2};      // models rebuilt, every frame registered to one
  double leaf{0.02};  // m, the frames and the models are downsampled to it
  /// m, correspondences farther apart are not used; a registration that
  /// moves a frame by more than this, or turns it by more than
  /// max_distance / 1 m (rad), is refused and the frame stays where it was
  double max_distance{0.03};
  int iterations{30};  // ICP iterations per frame and round
};

struct ModelRefinementResult {
  std::vector<Eigen::Isometry3d> poses;  // X_WO of every frame
  size_t refused{0};  // frame registrations refused over all rounds
};

/// Frame-to-model refinement: each frame's points (`frames[i]`, in its
/// optical frame) registered point to plane to the cloud the other frames
/// make at the current poses (of the odd frames for an even one, and the
/// other way round), in `rounds` rounds; then the poses move together so
/// the first keeps its place, as the pose graph holds it. RGB-D odometry's
/// registrations err in one direction along a scan (exp2's estimate turned
/// 0.15° too far and slipped 14 mm over 30 frames, with exact depth too):
/// a registration constrains a pose only against its neighbours, where the
/// model holds every frame that saw the same surfaces.
ModelRefinementResult RefineAgainstModel(
    const std::vector<std::vector<Eigen::Vector3f>>& frames,
    const std::vector<Eigen::Isometry3d>& poses,
    const ModelRefinementOptions& options);

}  // namespace climb::tem::internal
