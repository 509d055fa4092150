#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "models/camera.h"
#include "tem/evaluation.h"
#include "tem/point_cloud.h"
#include "tem/trajectory.h"

namespace climb::tem {

/// Where the mapper takes each frame's pose X_WO from.
enum class PoseSource {
  kTruth,     // the dataset's ground truth
  kOdometry,  // ground truth corrupted by a seeded drifting random walk
  /// estimated from the colour and depth images: RGB-D odometry from the
  /// drifting odometry's guess, registrations to the previous frames and
  /// loop closures between keyframes, one pose graph optimised at Finish
  kEstimated,
};
std::string ToString(PoseSource source);
/// "truth", "odometry" or "estimated"; throws std::invalid_argument
/// otherwise.
PoseSource PoseSourceFromString(const std::string& name);

/// How the frames are fused into one cloud.
enum class Fusion {
  kVoxel,  // every back-projected point into a voxel grid (PCL VoxelGrid)
  /// a truncated signed distance volume (Open3D's ScalableTSDFVolume),
  /// whose zero crossing is the cloud: noise averages out along each ray
  kTsdf,
};
std::string ToString(Fusion fusion);
/// "voxel" or "tsdf"; throws std::invalid_argument otherwise.
Fusion FusionFromString(const std::string& name);

/// Simulated odometry: each frame-to-frame motion of the true trajectory is
/// applied with a random error whose standard deviation grows with the
/// distance and the angle travelled (a random walk, so the drift grows with
/// the square root of the path length).
struct OdometryDrift {
  double translation_per_metre{0.02};  // σ of the position error, m per m
  double rotation_per_metre{0.005};    // σ of the rotation error, rad per m
  double rotation_per_radian{0.02};    // σ of the rotation error, rad per rad
};

struct MappingOptions {
  Fusion fusion{Fusion::kVoxel};
  double leaf{0.005};     // voxel size (m) of the fused map, both fusions
  double min_range{0.5};  // depth kept in [min_range, max_range] (m)
  double max_range{4.5};
  int outlier_neighbours{20};  // statistical outlier removal: k (0 = off)
  double outlier_stddev{2.0};  // keep mean distance < μ + stddev·σ
  /// judge each point's mean distance against the spacing the frames that
  /// saw it sampled its surface at (internal::RelativeSpacing), not the
  /// cloud's alone: a far surface seen by few frames is sparse, not an
  /// outlier (girder's end posts, seen by three frames at the image's edge,
  /// were lost without it). It keeps the far ground too, which the
  /// modelling's plane removal takes
  bool outlier_range_aware{true};
  PoseSource poses{PoseSource::kTruth};
  OdometryDrift drift;
  std::uint64_t seed{1};          // of the odometry drift
  bool icp{false};                // register each frame to the map so far
  double icp_max_distance{0.05};  // m, correspondence rejection distance
  int icp_iterations{30};
  double icp_leaf{0.02};  // m, frames are downsampled for ICP
  /// TSDF: the signed distance is truncated at ± this (m)
  double tsdf_truncation{0.02};
  /// Estimated poses: each frame is registered to this many previous
  /// frames (1 = frame to frame only)
  int odometry_window{2};
  /// pixels whose depths differ by more than this (m) are not matched
  double odometry_depth_diff{0.02};
  /// every this-many-th frame is a keyframe; keyframes beyond the window
  /// whose estimated views are within loop_distance (m, between the camera
  /// centres) and loop_angle (rad) are registered as loop closures
  int keyframe_interval{5};
  double loop_distance{1.0};
  double loop_angle{0.5};
  /// Estimated poses, after the pose graph: rounds of frame-to-model
  /// refinement (0 = none), each registering every frame point to plane to
  /// the cloud of all frames, downsampled to refinement_leaf (m), with
  /// correspondences within refinement_distance (m)
  int refinement_rounds{2};
  double refinement_leaf{0.02};
  double refinement_distance{0.03};

  /// Throws std::invalid_argument naming the field, value and allowed range.
  void Validate() const;
};

/// Diagnostics of Mapper::Finish.
struct MappingSummary {
  size_t frames{0};
  size_t points_back_projected{0};  // valid pixels within the range limits
  size_t points_fused{0};           // after the voxel grid
  size_t points_kept{0};            // after outlier removal
  /// Estimated X_WO of every frame (the ground truth for kTruth), at
  /// timestamps[i] (s).
  std::vector<Eigen::Isometry3d> poses;
  std::vector<double> timestamps;
  /// The estimate against the true poses (TUM's definitions).
  TrajectoryErrors trajectory;
  size_t icp_converged{0};  // frames whose ICP converged
  /// Estimated poses: frames whose registration to the previous frame
  /// failed or disagreed with the odometry by more than 5 cm or 0.05 rad;
  /// their motion is the odometry's
  std::vector<size_t> tracking_lost;
  size_t registrations{0};  // pose-graph edges from registrations
  size_t loops_tried{0};    // keyframe pairs registered as loop closures
  size_t loops_kept{0};     // of them, kept by the pose graph
  /// frame-to-model registrations refused (moved the frame too far)
  size_t refinements_refused{0};
  double seconds_back_projection{0};
  double seconds_fusion{0};
  double seconds_icp{0};
  double seconds_tracking{0};  // registrations and the pose graph
  double seconds_outliers{0};
};

struct MapResult {
  PointCloud cloud;
  MappingSummary summary;
  /// The cloud against the true surfaces, when the caller knows them.
  std::optional<SurfaceDistances> surface;
};

/// Fuses depth frames into one world cloud: the frame's pose (true,
/// drifting odometry optionally corrected by ICP against the map so far, or
/// estimated from the images), TSDF or voxel-grid fusion, statistical
/// outlier removal. With estimated poses the frames are kept and fused at
/// Finish, once the pose graph is optimised.
class Mapper {
 public:
  /// Throws std::invalid_argument for bad options or intrinsics.
  Mapper(const models::CameraIntrinsics& K, const MappingOptions& options);
  ~Mapper();
  Mapper(const Mapper&) = delete;
  Mapper& operator=(const Mapper&) = delete;

  /// Adds one frame taken at `timestamp` (s) from `X_WO_true` (required for
  /// every pose source: odometry is simulated from it, and the estimate is
  /// compared with it). `rgb`, the colour image registered with the depth,
  /// is required for estimated poses and ignored otherwise. `registration`,
  /// when given, is the frame's depth with the pixels `depth` leaves out of
  /// the map still in (the robot's: it holds still while it scans, so its
  /// pixels are static scene to register on, though not truss; holes cut
  /// in the depth alone give the photometric term false edges). Throws
  /// std::invalid_argument when an image size differs from the intrinsics
  /// or the colour image is missing.
  void Add(const models::DepthImage& depth, const Eigen::Isometry3d& X_WO_true,
           double timestamp, const models::RgbImage* rgb = nullptr,
           const models::DepthImage* registration = nullptr);
  /// The fused, filtered cloud and the diagnostics. Call once.
  MapResult Finish();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Back-projects the valid pixels of `depth` with depth in [min_range,
/// max_range] to points in W: p_WQ = X_WO · (z · K⁻¹ [u, v, 1]).
std::vector<Eigen::Vector3f> BackProject(const models::DepthImage& depth,
                                         const models::CameraIntrinsics& K,
                                         const Eigen::Isometry3d& X_WO,
                                         double min_range, double max_range);

}  // namespace climb::tem
