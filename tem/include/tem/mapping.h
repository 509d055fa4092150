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
};
std::string ToString(PoseSource source);
/// "truth" or "odometry"; throws std::invalid_argument otherwise.
PoseSource PoseSourceFromString(const std::string& name);

/// How the frames are fused into one cloud.
enum class Fusion {
  kVoxel,  // every back-projected point into a voxel grid (PCL VoxelGrid)
  /// a truncated signed distance volume (Open3D's VoxelBlockGrid), whose
  /// zero crossing is the cloud: noise averages out along each ray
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
  PoseSource poses{PoseSource::kTruth};
  OdometryDrift drift;
  std::uint64_t seed{1};          // of the odometry drift
  bool icp{false};                // register each frame to the map so far
  double icp_max_distance{0.05};  // m, correspondence rejection distance
  int icp_iterations{30};
  double icp_leaf{0.02};  // m, frames are downsampled for ICP
  /// TSDF: the signed distance is truncated at ± this (m)
  double tsdf_truncation{0.02};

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
  double seconds_back_projection{0};
  double seconds_fusion{0};
  double seconds_icp{0};
  double seconds_outliers{0};
};

struct MapResult {
  PointCloud cloud;
  MappingSummary summary;
  /// The cloud against the true surfaces, when the caller knows them.
  std::optional<SurfaceDistances> surface;
};

/// Fuses depth frames into one world cloud: the frame's pose (true, or
/// drifting odometry optionally corrected by ICP against the map so far),
/// TSDF or voxel-grid fusion, statistical outlier removal.
class Mapper {
 public:
  /// Throws std::invalid_argument for bad options or intrinsics.
  Mapper(const models::CameraIntrinsics& K, const MappingOptions& options);
  ~Mapper();
  Mapper(const Mapper&) = delete;
  Mapper& operator=(const Mapper&) = delete;

  /// Adds one frame taken at `timestamp` (s) from `X_WO_true` (required for
  /// every pose source: odometry is simulated from it). Throws
  /// std::invalid_argument when the image size differs from the intrinsics.
  void Add(const models::DepthImage& depth, const Eigen::Isometry3d& X_WO_true,
           double timestamp);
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
