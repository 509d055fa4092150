#pragma once

#include <Eigen/Geometry>
#include <string>
#include <vector>

namespace climb::sensors {

/// Kinect-v2-like time-of-flight noise. Every field is settable in a
/// scenario (sensor.noise); `noise: none` clears `enabled`.
struct NoiseParams {
  bool enabled{true};
  std::string model{"kinect2"};
  /// Axial σ_z[mm] = c0 + c1 z + c2 z² + c3 z^1.5 θ²/(π/2 − θ)², z in metres,
  /// θ the incidence angle (Fankhauser et al. 2015, Kinect v2).
  double axial_c0{1.5};
  double axial_c1{-0.5};
  double axial_c2{0.3};
  double axial_c3{0.1};
  /// Pixel-position jitter: a pixel reports the depth of the pixel at
  /// round(σ·n) columns and rows away, n standard normal (whole pixels; at
  /// σ = 0.5 the offsets' spread is 0.55 px, below σ ≈ 0.3 it is mostly 0).
  double lateral_sigma_px{0.5};
  /// No return beyond this incidence angle (rad; 80°).
  double grazing_angle{1.396};
  /// Mixed ("flying") pixels at depth discontinuities: dropped when true,
  /// otherwise kept at a depth uniformly between the near and the far
  /// surface (an edge against no return is always dropped).
  bool drop_flying_pixels{true};
  /// Depth jump to a 4-neighbour that marks a discontinuity (m).
  double flying_pixel_threshold{0.05};
  /// Fraction of returns lost at random.
  double dropout{0.002};
};

/// Depth camera (default: Kinect v2 depth camera, square pixels).
struct CameraParams {
  int width{512};
  int height{424};
  double fovy{1.0472};    // rad, vertical field of view (60°)
  double min_range{0.5};  // m
  double max_range{4.5};  // m
};

/// Where the camera goes, one pose per frame.
struct SensorTrajectory {
  std::string type{"orbit"};  // "orbit", "poses", "eye_in_hand"
  /// orbit: an arc around `target` at horizontal distance `radius` and
  /// camera height `height`, from `arc_start` over `arc` radians (angles
  /// around W's z, 0 along +x), looking at `target`.
  Eigen::Vector3d target{Eigen::Vector3d::Zero()};
  double radius{2.5};
  double height{1.2};
  double arc_start{-2.356};
  double arc{1.571};
  int frames{30};
  /// poses: explicit X_WO, one per frame.
  std::vector<Eigen::Isometry3d> poses;
  /// eye_in_hand: the camera rides on this gripper.
  int gripper{1};
};

struct SensorConfig {
  CameraParams camera;
  SensorTrajectory trajectory;
  NoiseParams noise;
};

}  // namespace climb::sensors
