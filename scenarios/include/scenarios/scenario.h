#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "models/truss.h"
#include "sensors/sensor_config.h"
#include "sim/scene.h"
#include "tem/evaluation.h"
#include "tem/mapping.h"
#include "tem/modelling.h"

namespace climb::scenarios {

/// A bad scenario: the message starts with "file:line:column: key.path:" and
/// says the value and what is allowed. The CLI exits with code 2 on it.
class ScenarioError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Other bad input to the loop's tools: an option, a folder, a results
/// folder. The message names it, its value and what is allowed; the CLI
/// exits with code 2 on it.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Parameters of a truss generator (scenario key truss.generator).
struct GeneratorParams {
  // "random", "ladder", "scaffold_bay", "tower", "girder"
  std::string type{"random"};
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
  // tower: a square tower of `lifts` lifts of lift_height on a bay_width
  // square; bracing "none", "single" (every face's diagonals rise the same
  // way) or "alternating" (reversed every lift: a zigzag up each face)
  std::string bracing{"alternating"};
  // girder: a plane girder (y = 0) of `panels` panels over `span`, `depth`
  // between its chords, on two posts `elevation` high; pattern "pratt"
  // (verticals, diagonals falling toward midspan) or "warren" (diagonals
  // only, alternating)
  std::string pattern{"pratt"};
  double span{6.0};   // m
  double depth{1.2};  // m, chord centre lines
  int panels{4};
  double elevation{1.5};  // m, foot linkers to the bottom chord
};

// the sensor's parameters are the sensors module's own types
using sensors::CameraParams;
using sensors::NoiseParams;
using sensors::SensorConfig;
using sensors::SensorTrajectory;

struct Goal {
  Eigen::Vector3d point{Eigen::Vector3d::Zero()};  // W
  double tolerance{0.15};                          // m
};

/// Parameters of mapping, initial modelling, TEM and evaluation (scenario
/// key `modelling`, or a `--config` file with the same four sections).
struct ModellingConfig {
  tem::MappingOptions mapping;
  tem::InitialOptions initial;
  tem::TemOptions tem;
  tem::EvaluationOptions evaluation;
};

/// A loaded, validated scenario.
struct Scenario {
  std::string name;    // file stem unless `name:` is given
  std::string source;  // the file it came from
  std::uint64_t seed{1};
  models::Truss truss;
  bool generated{false};
  GeneratorParams generator;  // when generated
  models::RobotPlacement start;
  Goal goal;
  SensorConfig sensor;
  /// robot.camera: the grippers' cameras (used by the `online` model)
  sensors::HandCamera hand_camera;
  ModellingConfig modelling;
};

/// Reads a modelling config: a mapping with the optional sections mapping,
/// initial, tem and evaluation (the fields of the tem options structs).
/// Throws ScenarioError ("file:line:col: key.path: ...").
ModellingConfig ParseModellingConfig(const std::string& yaml,
                                     const std::string& source);
ModellingConfig LoadModellingConfig(const std::string& path);

/// Reads and validates a scenario file. Throws ScenarioError. `seed`, when
/// given, replaces the file's top-level seed before anything is generated,
/// so a generator without a seed of its own builds the truss of that seed
/// (a sweep over seeds is then a sweep over trusses).
Scenario LoadScenario(const std::string& path,
                      std::optional<std::uint64_t> seed = std::nullopt);
/// Same, from text; `source` names it in messages.
Scenario ParseScenario(const std::string& yaml, const std::string& source,
                       std::optional<std::uint64_t> seed = std::nullopt);

/// The folder of the shipped scenarios (exp1.yaml, ...).
std::string ShippedScenarioDir();

/// A scenario argument is a path to a file, or the name of a shipped
/// scenario ("exp1"). Returns the file's path; throws UsageError when it is
/// neither (naming a folder as such).
std::string ResolveScenario(const std::string& arg);

/// Keeps the first `frames` frames of the trajectory (frames < 0: all).
/// Throws UsageError naming `option` (e.g. "--frames") for a count out of
/// 1..100000 or beyond a pose list.
void LimitFrames(int frames, sensors::SensorTrajectory* trajectory,
                 const std::string& option = "--frames");

}  // namespace climb::scenarios
