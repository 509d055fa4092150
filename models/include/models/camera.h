#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

namespace climb::models {

/// Pinhole intrinsics of a depth camera in pixels. Pixel (u, v) has its
/// centre at column u, row v (row 0 at the top); a point p_OQ in the optical
/// frame O (+z forward, +y down) projects to u = fx·x/z + cx, v = fy·y/z + cy.
struct CameraIntrinsics {
  int width{512};
  int height{424};
  double fx{365.0};
  double fy{365.0};
  double cx{255.5};
  double cy{211.5};

  /// Square pixels with the principal point at the image centre, from the
  /// vertical field of view (radians).
  static CameraIntrinsics FromFovy(int width, int height, double fovy);
  /// Vertical and horizontal fields of view (radians).
  double Fovy() const;
  double Fovx() const;
  /// Throws std::invalid_argument naming the field, value and rule.
  void Validate() const;

  /// The ray through pixel centre (u, v) in O, with z = 1.
  Eigen::Vector3d Ray(double u, double v) const {
    return {(u - cx) / fx, (v - cy) / fy, 1.0};
  }
};

/// A metric depth image: z along the optical axis in metres, 0 = no return,
/// row-major in image order (row 0 at the top).
struct DepthImage {
  int width{0};
  int height{0};
  std::vector<float> depth;

  DepthImage() = default;
  DepthImage(int w, int h) : width(w), height(h), depth(size_t(w) * h, 0.0f) {}
  float& at(int u, int v) { return depth[size_t(v) * width + u]; }
  float at(int u, int v) const { return depth[size_t(v) * width + u]; }
  /// Number of pixels with a return (depth > 0).
  size_t ValidCount() const;
};

/// 8-bit RGB, row-major, image order.
struct RgbImage {
  int width{0};
  int height{0};
  std::vector<std::uint8_t> rgb;  // 3 bytes per pixel
};

/// Per-pixel labels (16-bit), image order. See sensors' mask legend.
struct LabelImage {
  int width{0};
  int height{0};
  std::vector<std::uint16_t> label;
};

/// Rotation between MuJoCo's camera frame C (looks along −z, +y up) and the
/// optical frame O (+z forward, +y down): R_CO = diag(1, −1, −1).
inline Eigen::Matrix3d RotationCameraToOptical() {
  return Eigen::Vector3d(1, -1, -1).asDiagonal();
}

/// X_WO of a camera at p_WC looking at p_WT with world +z as "up" in the
/// image (image +y points down). Throws std::invalid_argument if the two
/// points coincide.
Eigen::Isometry3d LookAtOptical(const Eigen::Vector3d& p_WC,
                                const Eigen::Vector3d& p_WT);

}  // namespace climb::models
