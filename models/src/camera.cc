#include "models/camera.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "models/check.h"

namespace climb::models {

CameraIntrinsics CameraIntrinsics::FromFovy(int width, int height,
                                            double fovy) {
  CameraIntrinsics k;
  k.width = width;
  k.height = height;
  k.fy = 0.5 * height / std::tan(0.5 * fovy);
  k.fx = k.fy;
  k.cx = 0.5 * (width - 1);
  k.cy = 0.5 * (height - 1);
  return k;
}

double CameraIntrinsics::Fovy() const {
  return 2.0 * std::atan(0.5 * height / fy);
}
double CameraIntrinsics::Fovx() const {
  return 2.0 * std::atan(0.5 * width / fx);
}

void CameraIntrinsics::Validate() const {
  const char* s = "CameraIntrinsics";
  RequireField(width >= 1 && width <= 8192, s, "width", width,
               "1..8192 pixels");
  RequireField(height >= 1 && height <= 8192, s, "height", height,
               "1..8192 pixels");
  RequireField(std::isfinite(fx) && fx > 0, s, "fx", fx,
               "a finite number > 0 (pixels)");
  RequireField(std::isfinite(fy) && fy > 0, s, "fy", fy,
               "a finite number > 0 (pixels)");
  RequireField(std::isfinite(cx), s, "cx", cx, "a finite number (pixels)");
  RequireField(std::isfinite(cy), s, "cy", cy, "a finite number (pixels)");
}

size_t DepthImage::ValidCount() const {
  return static_cast<size_t>(std::count_if(depth.begin(), depth.end(),
                                           [](float z) { return z > 0.0f; }));
}

Eigen::Isometry3d LookAtOptical(const Eigen::Vector3d& p_WC,
                                const Eigen::Vector3d& p_WT) {
  const Eigen::Vector3d forward = p_WT - p_WC;
  if (!(forward.norm() > 1e-9)) {
    throw std::invalid_argument(
        fmt::format("LookAtOptical: camera position and look-at point coincide "
                    "at [{}, {}, {}]",
                    p_WC.x(), p_WC.y(), p_WC.z()));
  }
  // O: z forward, x right, y down (image rows); world z is "up"
  const Eigen::Vector3d z = forward.normalized();
  Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ());
  if (x.norm() < 1e-9)
    x = Eigen::Vector3d::UnitX();  // looking straight up/down
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
  X_WO.linear().col(0) = x;
  X_WO.linear().col(1) = y;
  X_WO.linear().col(2) = z;
  X_WO.translation() = p_WC;
  return X_WO;
}

}  // namespace climb::models
