#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "models/truss.h"
#include "sim/scene.h"

namespace climb::scenarios {

/// A bad scenario: the message starts with "file:line:column: key.path:" and
/// says the value and what is allowed. The CLI exits with code 2 on it.
class ScenarioError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Parameters of a truss generator (scenario key truss.generator).
struct GeneratorParams {
  std::string type{"random"};  // "random", "ladder", "scaffold_bay"
  std::uint64_t seed{1};
  // random: N members on a jittered lattice of nodes `spacing` apart
  int members{10};
  double spacing{1.3};            // m, node-to-node distance
  double jitter{0.08};            // m, node position jitter
  double radius_min{0.022};       // m
  double radius_max{0.035};       // m
  double linker_half_size{0.05};  // m, box linkers at the nodes
  // ladder: rails from the foot linkers up `height`, rungs every
  // height / rungs (the top rung at the top); members are 0.8–2.5 m long
  double height{3.0};  // m, rail height (foot to top linker)
  double width{1.0};   // m, rail spacing (linker centres)
  int rungs{3};
  // scaffold_bay: the brace spans one lift of a long face, so
  // sqrt(bay_length² + lift_height²) must stay near 2.5 m
  double bay_length{2.0};   // m
  double bay_width{1.0};    // m
  double lift_height{1.5};  // m
  int lifts{1};
};

/// Kinect-v2-like noise (sensors/ applies it; here it is parsed and checked).
struct NoiseParams {
  bool enabled{true};  // false for `noise: none`
  std::string model{"kinect2"};
  // axial σ_z[mm] = c0 + c1 z + c2 z² + c3 z^1.5 θ²/(π/2 − θ)² (Fankhauser
  // 2015)
  double axial_c0{1.5};
  double axial_c1{-0.5};
  double axial_c2{0.3};
  double axial_c3{0.1};
  double lateral_sigma_px{0.5};         // pixel-position jitter, pixels
  double grazing_angle{1.396};          // rad (80°): no return beyond it
  bool drop_flying_pixels{true};        // mixed pixels at depth discontinuities
  double flying_pixel_threshold{0.05};  // m, depth jump that marks an edge
  double dropout{0.002};                // fraction of pixels with no return
};

/// Depth camera intrinsics (default: Kinect v2 depth camera).
struct CameraParams {
  int width{512};
  int height{424};
  double fovy{1.0472};    // rad, vertical field of view (60°)
  double min_range{0.5};  // m
  double max_range{4.5};  // m
};

struct SensorTrajectory {
  std::string type{"orbit"};  // "orbit", "poses", "eye_in_hand"
  // orbit: an arc around `target` at `radius` (horizontal distance) and
  // `height` (z of the camera), from `arc_start` over `arc` radians
  Eigen::Vector3d target{Eigen::Vector3d::Zero()};
  double radius{2.5};
  double height{1.2};
  double arc_start{-2.356};  // rad, angle of the first pose around z
  double arc{1.571};         // rad
  int frames{30};
  // poses: explicit X_WO (position + look-at point), one per frame
  std::vector<Eigen::Isometry3d> poses;
  // eye_in_hand: camera on this gripper, looking along its approach axis
  int gripper{1};
};

struct SensorConfig {
  CameraParams camera;
  SensorTrajectory trajectory;
  NoiseParams noise;
};

struct Goal {
  Eigen::Vector3d point{Eigen::Vector3d::Zero()};  // W
  double tolerance{0.15};                          // m
};

/// A loaded, validated scenario.
struct Scenario {
  std::string name;    // file stem unless `name:` is given
  std::string source;  // the file it came from
  std::uint64_t seed{1};
  models::Truss truss;
  bool generated{false};
  GeneratorParams generator;  // when generated
  sim::RobotPlacement start;
  Goal goal;
  SensorConfig sensor;
};

/// Reads and validates a scenario file. Throws ScenarioError.
Scenario LoadScenario(const std::string& path);
/// Same, from text; `source` names it in messages.
Scenario ParseScenario(const std::string& yaml, const std::string& source);

}  // namespace climb::scenarios
