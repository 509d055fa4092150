// TsdfVolume on Open3D's ScalableTSDFVolume. Open3D 0.16's tensor
// VoxelBlockGrid was tried first: its extracted surfaces lie about one voxel
// off the true ones (the ground at z = −5 mm with 5 mm voxels, exact depth),
// where the ScalableTSDFVolume's lie within 0.2 mm.
#include "tsdf.h"

#include <open3d/camera/PinholeCameraIntrinsic.h>
#include <open3d/geometry/Image.h>
#include <open3d/geometry/PointCloud.h>
#include <open3d/geometry/RGBDImage.h>
#include <open3d/pipelines/integration/ScalableTSDFVolume.h>

#include <algorithm>
#include <cstring>

namespace climb::tem::internal {
namespace {

namespace integration = open3d::pipelines::integration;

// an Open3D image of w × h pixels of `channels` × `bytes`
open3d::geometry::Image MakeImage(int w, int h, int channels, int bytes) {
  open3d::geometry::Image image;
  image.Prepare(w, h, channels, bytes);
  return image;
}

}  // namespace

struct TsdfVolume::Impl {
  TsdfOptions options;
  open3d::camera::PinholeCameraIntrinsic K;
  integration::ScalableTSDFVolume volume;
  // the volume reads no colour (NoColor) but wants an RGB image of the
  // depth's size in every RGBDImage
  open3d::geometry::Image no_color;
  bool integrated{false};

  Impl(const models::CameraIntrinsics& k, const TsdfOptions& o)
      : options(o),
        K(k.width, k.height, k.fx, k.fy, k.cx, k.cy),
        volume(o.voxel, o.truncation,
               integration::TSDFVolumeColorType::NoColor),
        no_color(MakeImage(k.width, k.height, 3, 1)) {}
};

TsdfVolume::TsdfVolume(const models::CameraIntrinsics& K,
                       const TsdfOptions& options)
    : impl_(std::make_unique<Impl>(K, options)) {}

TsdfVolume::~TsdfVolume() = default;

bool TsdfVolume::empty() const { return !impl_->integrated; }

void TsdfVolume::Integrate(const models::DepthImage& depth,
                           const Eigen::Isometry3d& X_WO) {
  Impl& s = *impl_;
  open3d::geometry::RGBDImage frame(s.no_color,
                                    MakeImage(depth.width, depth.height, 1, 4));
  // depth in metres, 0 (no information) outside the range limits
  float* z = frame.depth_.PointerAs<float>();
  for (size_t i = 0; i < depth.depth.size(); ++i) {
    const float d = depth.depth[i];
    z[i] = d >= s.options.min_range && d <= s.options.max_range ? d : 0.0f;
  }
  s.volume.Integrate(frame, s.K, X_WO.inverse().matrix());
  s.integrated = true;
}

std::vector<Eigen::Vector3f> TsdfVolume::ExtractPoints() {
  Impl& s = *impl_;
  std::vector<Eigen::Vector3f> out;
  if (!s.integrated) return out;
  const auto cloud = s.volume.ExtractPointCloud();
  out.reserve(cloud->points_.size());
  for (const Eigen::Vector3d& p : cloud->points_)
    out.push_back(p.cast<float>());
  return out;
}

}  // namespace climb::tem::internal
