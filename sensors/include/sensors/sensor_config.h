#pragma once

#include <Eigen/Geometry>
#include <string>
#include <vector>

namespace climb::sensors {

/// Depth noise of a time-of-flight (Kinect v2) or an active-stereo camera.
/// Every field is settable in a scenario (sensor.noise, robot.camera.noise);
/// `noise: none` clears `enabled`. The two models differ only in the axial
/// σ; the lateral jitter, grazing cut-off, flying pixels and dropout apply
/// to both.
struct NoiseParams {
  bool enabled{true};
  /// "kinect2": the axial_c* polynomial below. "stereo": the RMS depth error
  /// of a stereo matcher, σ_z = z² · stereo_subpixel / (fx · stereo_baseline)
  /// with fx the image's focal length in pixels (Grunnet-Jepsen et al.,
  /// "Tuning depth cameras for best performance", Intel RealSense white
  /// paper, 2019: the RMS error formula with subpixel ≈ 0.08 for a
  /// well-textured scene).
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
  /// stereo: the baseline between the two imagers (m) and the matcher's
  /// disparity noise (pixels). The defaults are the Intel RealSense D405's
  /// 18 mm baseline (its datasheet, rev. 2022) and the white paper's 0.08.
  double stereo_baseline{0.018};
  double stereo_subpixel{0.08};

  /// The near-range profile of a camera on the hand: the stereo model with
  /// the D405's figures. It sees only what the hand is close to, so edges
  /// are sharper and fewer returns are lost than a Kinect's at metres.
  static NoiseParams NearRangeStereo();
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

/// A depth camera on each gripper of the robot (scenario key robot.camera),
/// used by the `online` model source to look at a member before grasping it.
/// The defaults are a D405-like near-range stereo camera in its 424×240
/// mode: 58° vertical (89° horizontal) field of view, 7–50 cm range.
struct HandCamera {
  CameraParams camera{424, 240, 1.0123, 0.07, 0.5};
  NoiseParams noise{NoiseParams::NearRangeStereo()};
  /// Where the camera sits in its gripper's grasp frame G (m); it looks
  /// along −z_G, out through the jaws, with the image's x along x_G (the
  /// held member's axis).
  Eigen::Vector3d mount{0.0, 0.06, 0.12};
  /// Frames taken at each look.
  int frames{3};
};

struct SensorConfig {
  CameraParams camera;
  SensorTrajectory trajectory;
  NoiseParams noise;
};

}  // namespace climb::sensors
