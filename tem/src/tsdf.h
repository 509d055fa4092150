// A truncated signed distance volume (Open3D's ScalableTSDFVolume: voxel
// blocks allocated where surfaces are seen). This header
// speaks Eigen and models types: Open3D stays inside tsdf.cc.
#pragma once

#include <Eigen/Geometry>
#include <memory>
#include <vector>

#include "models/camera.h"

namespace climb::tem::internal {

struct TsdfOptions {
  double voxel{0.005};      // m
  double truncation{0.02};  // m, of the signed distance
  double min_range{0.5};    // depth kept in [min_range, max_range] (m)
  double max_range{4.5};
};

class TsdfVolume {
 public:
  TsdfVolume(const models::CameraIntrinsics& K, const TsdfOptions& options);
  ~TsdfVolume();
  TsdfVolume(const TsdfVolume&) = delete;
  TsdfVolume& operator=(const TsdfVolume&) = delete;

  /// Fuses `depth` (metres, 0 = no return) seen from X_WO.
  void Integrate(const models::DepthImage& depth,
                 const Eigen::Isometry3d& X_WO);
  /// The zero crossings of the signed distance along the voxel edges.
  std::vector<Eigen::Vector3f> ExtractPoints();
  bool empty() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace climb::tem::internal
