#include "scenarios/scenario.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <queue>
#include <sstream>
#include <string>
#include <vector>

#include "models/climbot.h"
#include "models/truss.h"

namespace climb::scenarios {
namespace {

bool Contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

// a valid explicit scenario that the error cases below break one line at a
// time (line numbers in comments)
constexpr const char* kMinimal = R"(truss:
  members:
    - {id: m0, a: [0, 0, 0.5], b: [1.5, 0, 0.5], radius: 0.03}
robot:
  start: {member: m0}
goal:
  point: [1.0, 0, 0.5]
)";

// the message of the ScenarioError that parsing `yaml` throws
std::string ErrorOf(const std::string& yaml,
                    const std::string& source = "bad.yaml") {
  try {
    ParseScenario(yaml, source);
  } catch (const ScenarioError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no ScenarioError for:\n" << yaml;
  return "";
}

// the error names the file, the 1-based line and the key path up front
void ExpectErrorAt(const std::string& yaml, int line, const std::string& path) {
  const std::string message = ErrorOf(yaml);
  EXPECT_EQ(message.rfind(fmt::format("bad.yaml:{}:", line), 0), 0u) << message;
  EXPECT_TRUE(Contains(message, fmt::format(": {}: ", path))) << message;
}

// ------------------------------------------------------------ valid ----

TEST(ParseScenario, FillsDefaults) {
  const Scenario sc = ParseScenario(kMinimal, "dir/minimal.yaml");
  EXPECT_EQ(sc.name, "minimal");
  EXPECT_EQ(sc.source, "dir/minimal.yaml");
  EXPECT_EQ(sc.seed, 1u);
  EXPECT_FALSE(sc.generated);
  ASSERT_EQ(sc.truss.members.size(), 1u);
  EXPECT_EQ(sc.truss.ground_height, 0.0);
  // the start defaults to the middle of the member, angle 0, gripper 1
  EXPECT_EQ(sc.start.member, "m0");
  EXPECT_DOUBLE_EQ(sc.start.s, 0.75);
  EXPECT_EQ(sc.start.angle, 0.0);
  EXPECT_EQ(sc.start.gripper, 1);
  EXPECT_TRUE(sc.goal.point.isApprox(Eigen::Vector3d(1.0, 0, 0.5)));
  EXPECT_EQ(sc.goal.tolerance, 0.15);
  // the sensor defaults of scenario.h, the orbit around the truss's centre
  EXPECT_EQ(sc.sensor.camera.width, 512);
  EXPECT_EQ(sc.sensor.camera.height, 424);
  EXPECT_EQ(sc.sensor.trajectory.type, "orbit");
  EXPECT_EQ(sc.sensor.trajectory.frames, 30);
  EXPECT_TRUE(
      sc.sensor.trajectory.target.isApprox(Eigen::Vector3d(0.75, 0, 0.5)));
  EXPECT_TRUE(sc.sensor.noise.enabled);
  EXPECT_EQ(sc.sensor.noise.model, "kinect2");
}

TEST(ParseScenario, ReadsEveryField) {
  const Scenario sc = ParseScenario(R"(name: full
seed: 42
truss:
  ground: -0.5
  linkers:
    - {id: L, position: [0, 0, 0], shape: sphere, size: [0.06]}
  members:
    - {id: p, a: L, b: [0, 0, 2], radius: 0.02}
robot:
  start: {member: p, s: 0.5, angle: 0.3, gripper: 2}
goal: {member: p, s: 1.5, tolerance: 0.05}
sensor:
  camera: {width: 640, height: 480, fovy: 0.8, min_range: 0.3, max_range: 6}
  trajectory: {type: orbit, target: [1, 2, 3], radius: 2, height: 1.5,
               arc_start: 0.5, arc: 3.0, frames: 12, gripper: 2}
  noise: {model: kinect2, axial_c0: 1, axial_c1: 0, axial_c2: 0.2,
          axial_c3: 0.05, lateral_sigma_px: 0.7, grazing_angle: 1.2,
          drop_flying_pixels: false, flying_pixel_threshold: 0.1, dropout: 0.01}
)",
                                    "full.yaml");
  EXPECT_EQ(sc.name, "full");
  EXPECT_EQ(sc.seed, 42u);
  EXPECT_EQ(sc.truss.ground_height, -0.5);
  ASSERT_EQ(sc.truss.linkers.size(), 1u);
  EXPECT_EQ(sc.truss.linkers[0].shape, models::LinkerShape::kSphere);
  EXPECT_EQ(sc.truss.linkers[0].size.x(), 0.06);
  EXPECT_EQ(sc.start.gripper, 2);
  EXPECT_EQ(sc.start.angle, 0.3);
  // a sphere end sits 0.06 m up the axis, so s = 1.5 is at z = 1.56
  EXPECT_NEAR(sc.goal.point.z(), 1.56, 1e-12);
  EXPECT_EQ(sc.goal.tolerance, 0.05);
  EXPECT_EQ(sc.sensor.camera.width, 640);
  EXPECT_EQ(sc.sensor.camera.max_range, 6.0);
  EXPECT_TRUE(sc.sensor.trajectory.target.isApprox(Eigen::Vector3d(1, 2, 3)));
  EXPECT_EQ(sc.sensor.trajectory.frames, 12);
  EXPECT_EQ(sc.sensor.trajectory.arc, 3.0);
  EXPECT_EQ(sc.sensor.trajectory.gripper, 2);
  EXPECT_FALSE(sc.sensor.noise.drop_flying_pixels);
  EXPECT_EQ(sc.sensor.noise.dropout, 0.01);
  EXPECT_EQ(sc.sensor.noise.grazing_angle, 1.2);
}

TEST(ParseScenario, ReadsTheHandCameras) {
  // without robot.camera: the D405-like defaults, stereo noise
  const Scenario plain = ParseScenario(kMinimal, "minimal.yaml");
  EXPECT_EQ(plain.hand_camera.camera.width, 424);
  EXPECT_EQ(plain.hand_camera.camera.min_range, 0.07);
  EXPECT_EQ(plain.hand_camera.noise.model, "stereo");
  EXPECT_EQ(plain.hand_camera.noise.stereo_baseline, 0.018);
  EXPECT_EQ(plain.hand_camera.frames, 3);
  const std::string yaml = R"(truss:
  members:
    - {id: m0, a: [0, 0, 0.5], b: [1.5, 0, 0.5], radius: 0.03}
robot:
  start: {member: m0}
  camera:
    camera: {width: 320, height: 240, fovy: 0.9, min_range: 0.1, max_range: 0.8}
    noise: {model: stereo, stereo_baseline: 0.05, stereo_subpixel: 0.1}
    mount: [0, 0.05, 0.1]
    frames: 5
goal:
  point: [1.0, 0, 0.5]
)";
  const Scenario sc = ParseScenario(yaml, "hand.yaml");
  EXPECT_EQ(sc.hand_camera.camera.width, 320);
  EXPECT_EQ(sc.hand_camera.camera.max_range, 0.8);
  EXPECT_EQ(sc.hand_camera.noise.stereo_baseline, 0.05);
  EXPECT_EQ(sc.hand_camera.noise.stereo_subpixel, 0.1);
  // a key not given keeps the near-range profile's value
  EXPECT_EQ(sc.hand_camera.noise.flying_pixel_threshold, 0.01);
  EXPECT_TRUE(sc.hand_camera.mount.isApprox(Eigen::Vector3d(0, 0.05, 0.1)));
  EXPECT_EQ(sc.hand_camera.frames, 5);
  // bad values name the line and the key
  std::string bad = yaml;
  bad.replace(bad.find("frames: 5"), 9, "frames: 0");
  ExpectErrorAt(bad, 10, "robot.camera.frames");
  bad = yaml;
  bad.replace(bad.find("stereo_baseline: 0.05"), 21, "stereo_baseline: -1");
  ExpectErrorAt(bad, 8, "robot.camera.noise.stereo_baseline");
  bad = yaml;
  bad.replace(bad.find("mount:"), 6, "mounts:");
  ExpectErrorAt(bad, 9, "robot.camera.mounts");
  // 20 mm off the gripper's axis: inside its 100 mm housing
  bad = yaml;
  bad.replace(bad.find("[0, 0.05, 0.1]"), 14, "[0, 0.02, 0.1]");
  ExpectErrorAt(bad, 9, "robot.camera.mount");
  EXPECT_TRUE(Contains(ErrorOf(bad), "outside the gripper's housing"));
  // the target's axis is 0.16 m away when the camera looks: 0.8 m from the
  // nearest return on, it never sees it
  bad = yaml;
  bad.replace(bad.find("min_range: 0.1"), 14, "min_range: 0.8");
  bad.replace(bad.find("max_range: 0.8"), 14, "max_range: 2.0");
  ExpectErrorAt(bad, 7, "robot.camera.camera");
  EXPECT_TRUE(Contains(ErrorOf(bad), "can never see the target"))
      << ErrorOf(bad);
}

TEST(ParseScenario, PutsMemberEndsOnLinkerSurfaces) {
  // box linkers 1.0 m apart centre to centre with half size 0.05 along the
  // axis: the member runs from face to face, 0.9 m (a few ulps of rounding)
  const Scenario sc = ParseScenario(R"(truss:
  linkers:
    - {id: A, position: [0, 0, 1], size: [0.05, 0.2, 0.2]}
    - {id: B, position: [1, 0, 1], size: [0.05, 0.2, 0.2]}
  members:
    - {id: ab, a: A, b: B, radius: 0.03}
    - {id: up, a: A, b: [0, 0, 2.5], radius: 0.03}
robot: {start: {member: ab}}
goal: {member: up}
)",
                                    "linkers.yaml");
  const models::Member& ab = sc.truss.MemberById("ab");
  EXPECT_NEAR(ab.Length(), 0.9, 1e-12);
  EXPECT_TRUE(ab.a.isApprox(Eigen::Vector3d(0.05, 0, 1), 1e-12));
  EXPECT_TRUE(ab.b.isApprox(Eigen::Vector3d(0.95, 0, 1), 1e-12));
  // a linker end toward a point leaves through the top face (half size 0.2)
  const models::Member& up = sc.truss.MemberById("up");
  EXPECT_TRUE(up.a.isApprox(Eigen::Vector3d(0, 0, 1.2), 1e-12));
  EXPECT_TRUE(up.b.isApprox(Eigen::Vector3d(0, 0, 2.5), 1e-12));
  // the default goal s is half of the member: 1.2 + 1.3 / 2
  EXPECT_NEAR(sc.goal.point.z(), 1.85, 1e-12);
}

TEST(ParseScenario, BuildsOpticalFramesFromPoses) {
  const Scenario sc = ParseScenario(std::string(kMinimal) + R"(sensor:
  trajectory:
    type: poses
    poses:
      - {position: [0.75, -2, 0.5], look_at: [0.75, 0, 0.5]}
      - {position: [0, 0, 3], look_at: [0, 0, 0]}
)",
                                    "poses.yaml");
  const SensorTrajectory& t = sc.sensor.trajectory;
  ASSERT_EQ(t.poses.size(), 2u);
  EXPECT_EQ(t.frames, 2);
  // looking along +y: +z forward = world +y, +x right = world +x, +y down
  const Eigen::Matrix3d R_WO = t.poses[0].linear();
  EXPECT_TRUE(R_WO.col(2).isApprox(Eigen::Vector3d::UnitY()));
  EXPECT_TRUE(R_WO.col(0).isApprox(Eigen::Vector3d::UnitX()));
  EXPECT_TRUE(R_WO.col(1).isApprox(-Eigen::Vector3d::UnitZ()));
  EXPECT_TRUE(
      t.poses[0].translation().isApprox(Eigen::Vector3d(0.75, -2, 0.5)));
  // looking straight down is still a proper rotation, +z toward the target
  const Eigen::Matrix3d R_WO1 = t.poses[1].linear();
  EXPECT_TRUE(R_WO1.col(2).isApprox(-Eigen::Vector3d::UnitZ()));
  EXPECT_NEAR(R_WO1.determinant(), 1.0, 1e-12);
  EXPECT_TRUE(
      (R_WO1.transpose() * R_WO1).isApprox(Eigen::Matrix3d::Identity()));
}

TEST(ParseScenario, NoiseNoneDisablesNoise) {
  const Scenario sc = ParseScenario(
      std::string(kMinimal) + "sensor: {noise: none}\n", "n.yaml");
  EXPECT_FALSE(sc.sensor.noise.enabled);
}

TEST(ParseScenario, GeneratedTrussDefaultsStartAndGoal) {
  // no robot, no goal: start on the first member (rung0, at the bottom), goal
  // at the middle of the member most transfers away, the top rung
  const Scenario sc = ParseScenario(R"(seed: 9
truss:
  ground: 0.5
  generator: {type: ladder, height: 3.0, rungs: 3, width: 1.0}
)",
                                    "gen.yaml");
  EXPECT_TRUE(sc.generated);
  EXPECT_EQ(sc.generator.type, "ladder");
  // the generator seed defaults to the scenario seed
  EXPECT_EQ(sc.generator.seed, 9u);
  EXPECT_EQ(sc.truss.members.size(), 9u);
  EXPECT_EQ(sc.start.member, "rung0");
  EXPECT_DOUBLE_EQ(sc.start.s, 0.45);
  const models::Member& top = sc.truss.MemberById("rung2");
  EXPECT_TRUE(sc.goal.point.isApprox(0.5 * (top.a + top.b), 1e-12));
  // the ladder stands on the ground at z = 0.5: the feet linkers' bottom faces
  // are 0.1 m above it
  EXPECT_EQ(sc.truss.ground_height, 0.5);
  double lowest = 1e9;
  for (const auto& l : sc.truss.linkers)
    lowest = std::min(lowest, l.position.z() - l.size.z());
  EXPECT_NEAR(lowest, 0.6, 1e-12);
}

TEST(ParseScenario, AcceptsGeneratorSeedOverride) {
  const Scenario a = ParseScenario(
      "seed: 3\ntruss: {generator: {type: random, members: 6, seed: 11}}\n",
      "a.yaml");
  const Scenario b = ParseScenario(
      "seed: 5\ntruss: {generator: {type: random, members: 6, seed: 11}}\n",
      "b.yaml");
  EXPECT_EQ(a.generator.seed, 11u);
  EXPECT_EQ(models::TrussToJson(a.truss), models::TrussToJson(b.truss));
}

// ------------------------------------------------------------ errors ----

TEST(ParseScenario, RejectsYamlSyntaxError) {
  const std::string message = ErrorOf(R"(truss:
  members:
    - {id: m0, a: [0, 0, 0.5], b: [1.5, 0, 0.5], radius: 0.03
robot:
  start: {member: m0}
)");
  // yaml-cpp notices the unclosed flow map where the next key starts
  EXPECT_EQ(message.rfind("bad.yaml:4:", 0), 0u);
  EXPECT_TRUE(Contains(message, "YAML syntax error: "));
}

TEST(ParseScenario, RejectsUnknownTopLevelKey) {
  const std::string yaml =
      std::string(kMinimal) + "goals: {point: [0, 0, 0]}\n";
  ExpectErrorAt(yaml, 8, "goals");
  EXPECT_TRUE(Contains(ErrorOf(yaml),
                       "goals: unknown key; allowed keys: name, "
                       "seed, truss, robot, goal, sensor"));
}

TEST(ParseScenario, RejectsUnknownNestedKey) {
  const std::string yaml = R"(truss:
  members:
    - {id: m0, a: [0, 0, 0.5], b: [1.5, 0, 0.5], radius: 0.03}
robot:
  start:
    member: m0
    grip: 1
goal:
  point: [1.0, 0, 0.5]
)";
  EXPECT_EQ(
      ErrorOf(yaml),
      "bad.yaml:7:5: robot.start.grip: unknown key; allowed keys: member, "
      "s, angle, gripper");
}

TEST(ParseScenario, RejectsUnknownKeyInMember) {
  ExpectErrorAt(R"(truss:
  members:
    - id: m0
      a: [0, 0, 0.5]
      b: [1.5, 0, 0.5]
      raduis: 0.03
)",
                6, "truss.members[0].raduis");
}

TEST(ParseScenario, RejectsDuplicateKey) {
  ExpectErrorAt(std::string(kMinimal) + "goal: {point: [0, 0, 1]}\n", 8,
                "goal");
}

TEST(ParseScenario, RejectsZeroLengthMember) {
  const std::string yaml = R"(truss:
  members:
    - {id: m0, a: [0, 0, 0.5], b: [1.5, 0, 0.5], radius: 0.03}
    - {id: m1, a: [0, 1, 0.5], b: [0, 1, 0.5], radius: 0.03}
)";
  ExpectErrorAt(yaml, 4, "truss.members[1]");
  EXPECT_TRUE(Contains(ErrorOf(yaml), "zero length"));
}

TEST(ParseScenario, RejectsMemberBetweenOverlappingLinkers) {
  // 0.05 m apart with half sizes 0.05: the faces cross, no member is left
  ExpectErrorAt(R"(truss:
  linkers:
    - {id: A, position: [0, 0, 1]}
    - {id: B, position: [0.05, 0, 1]}
  members:
    - {id: m0, a: A, b: B}
)",
                6, "truss.members[0]");
}

TEST(ParseScenario, RejectsNegativeRadius) {
  const std::string yaml = R"(truss:
  members:
    - {id: m0, a: [0, 0, 0.5], b: [1.5, 0, 0.5], radius: 0.03}
    - id: m1
      a: [0, 1, 0.5]
      b: [1.5, 1, 0.5]
      radius: -0.01
)";
  EXPECT_EQ(ErrorOf(yaml),
            "bad.yaml:7:15: truss.members[1].radius: -0.01 is not allowed; "
            "expected a number > 0 (metres)");
}

TEST(ParseScenario, RejectsMembersPassingThroughEachOther) {
  // two members crossing at (0.75, 0, 0.5) with no linker there: the error
  // points at the second one
  const std::string yaml = R"(truss:
  members:
    - {id: m0, a: [0, 0, 0.5], b: [1.5, 0, 0.5], radius: 0.03}
    - {id: m1, a: [0.75, -0.75, 0.5], b: [0.75, 0.75, 0.5], radius: 0.03}
)";
  ExpectErrorAt(yaml, 4, "truss.members[1]");
  EXPECT_TRUE(Contains(ErrorOf(yaml), "pass through each other"));
}

TEST(ParseScenario, RejectsDuplicateIds) {
  ExpectErrorAt(R"(truss:
  linkers:
    - {id: m0, position: [0, 0, 0]}
  members:
    - {id: m0, a: [0, 0, 0.5], b: [1.5, 0, 0.5], radius: 0.03}
)",
                5, "truss.members[0].id");
}

TEST(ParseScenario, RejectsUnknownLinkerId) {
  const std::string yaml = R"(truss:
  linkers:
    - {id: A, position: [0, 0, 0]}
  members:
    - {id: m0, a: A, b: Z, radius: 0.03}
)";
  ExpectErrorAt(yaml, 5, "truss.members[0].b");
  EXPECT_TRUE(Contains(ErrorOf(yaml), "(linkers: A)"));
}

TEST(ParseScenario, RejectsNonexistentStartMember) {
  const std::string yaml = R"(truss:
  members:
    - {id: m0, a: [0, 0, 0.5], b: [1.5, 0, 0.5], radius: 0.03}
robot:
  start:
    member: m9
goal:
  point: [1.0, 0, 0.5]
)";
  ExpectErrorAt(yaml, 6, "robot.start.member");
  EXPECT_TRUE(Contains(ErrorOf(yaml), "'m9' does not exist"));
}

TEST(ParseScenario, RejectsStartBeyondMember) {
  ExpectErrorAt(R"(truss:
  members:
    - {id: m0, a: [0, 0, 0.5], b: [1.5, 0, 0.5], radius: 0.03}
robot:
  start: {member: m0, s: 1.6}
goal:
  point: [1.0, 0, 0.5]
)",
                5, "robot.start.s");
}

TEST(ParseScenario, RejectsMissingStartMemberOnExplicitTruss) {
  ExpectErrorAt(R"(truss:
  members:
    - {id: m0, a: [0, 0, 0.5], b: [1.5, 0, 0.5], radius: 0.03}
robot:
  start: {s: 0.5}
goal:
  point: [1.0, 0, 0.5]
)",
                5, "robot.start.member");
}

TEST(ParseScenario, RejectsNonFiniteGoal) {
  for (const char* value : {".nan", ".inf", "-.inf"}) {
    const std::string yaml = fmt::format(R"(truss:
  members:
    - {{id: m0, a: [0, 0, 0.5], b: [1.5, 0, 0.5], radius: 0.03}}
robot:
  start: {{member: m0}}
goal:
  point: [1.0, {}, 0.5]
)",
                                         value);
    ExpectErrorAt(yaml, 7, "goal.point[1]");
    EXPECT_TRUE(Contains(ErrorOf(yaml), "expected a finite number")) << value;
  }
}

TEST(ParseScenario, RequiresGoalForExplicitTruss) {
  ExpectErrorAt(R"(truss:
  members:
    - {id: m0, a: [0, 0, 0.5], b: [1.5, 0, 0.5], radius: 0.03}
robot:
  start: {member: m0}
)",
                1, "goal");
}

TEST(ParseScenario, RejectsStringWhereNumberExpected) {
  const std::string yaml =
      std::string(kMinimal) + "sensor:\n  trajectory:\n    radius: far\n";
  ExpectErrorAt(yaml, 10, "sensor.trajectory.radius");
  EXPECT_TRUE(Contains(ErrorOf(yaml), "far is not a number"));
  // a quoted number is a string too
  ExpectErrorAt(
      std::string(kMinimal) + "sensor:\n  trajectory:\n    radius: '2'\n", 10,
      "sensor.trajectory.radius");
}

TEST(ParseScenario, RejectsNonIntegerWhereIntegerExpected) {
  ExpectErrorAt(std::string(kMinimal) + "sensor:\n  camera: {width: 512.5}\n",
                9, "sensor.camera.width");
  ExpectErrorAt("seed: -1\n" + std::string(kMinimal), 1, "seed");
}

TEST(ParseScenario, RejectsOutOfRangeValues) {
  const std::string yaml =
      std::string(kMinimal) + "sensor:\n  camera:\n    fovy: 4.0\n";
  // the range is sensors::ValidateCamera's; the place is the loader's
  EXPECT_EQ(ErrorOf(yaml),
            "bad.yaml:10:11: sensor.camera.fovy: 4.0 is not allowed; expected "
            "0 < fovy < pi rad");
  ExpectErrorAt(std::string(kMinimal) + "sensor:\n  camera: {width: 8}\n", 9,
                "sensor.camera.width");
  ExpectErrorAt(std::string(kMinimal) +
                    "sensor:\n  camera: {min_range: 2, max_range: 1}\n",
                9, "sensor.camera.max_range");
  EXPECT_TRUE(Contains(ErrorOf(std::string(kMinimal) +
                               "sensor:\n  camera: {min_range: 2, max_range: "
                               "1}\n"),
                       "1 is not allowed; expected > min_range = 2 m"));
  ExpectErrorAt(std::string(kMinimal) + "sensor:\n  trajectory: {frames: 0}\n",
                9, "sensor.trajectory.frames");
  ExpectErrorAt(std::string(kMinimal) + "sensor:\n  noise: {dropout: 1.0}\n", 9,
                "sensor.noise.dropout");
  ExpectErrorAt(
      std::string(kMinimal) + "sensor:\n  noise: {grazing_angle: 1.6}\n", 9,
      "sensor.noise.grazing_angle");
  ExpectErrorAt(
      std::string(kMinimal) + "sensor:\n  noise: {lateral_sigma_px: -1}\n", 9,
      "sensor.noise.lateral_sigma_px");
  ExpectErrorAt(std::string(kMinimal) + "sensor:\n  noise: loud\n", 9,
                "sensor.noise");
  ExpectErrorAt(
      std::string(kMinimal) + "sensor:\n  trajectory: {type: spiral}\n", 9,
      "sensor.trajectory.type");
}

// the stages' Validate() own the ranges; the loader reads the numbers as
// written and points a rejected field at the line of its key
TEST(ParseScenario, PointsStageValidateErrorsAtTheirKey) {
  const std::string yaml = std::string(kMinimal) + R"(sensor:
  trajectory:
    type: orbit
    arc: 7
modelling:
  mapping:
    drift:
      rotation_per_metre: 2
  tem:
    epsilon: 0.4
    lambda: 0.5
)";
  // sensors::ValidateTrajectory (a range the loader used to keep alone)
  EXPECT_EQ(ErrorOf(yaml),
            "bad.yaml:11:10: sensor.trajectory.arc: 7 is not allowed; "
            "expected -2 pi <= arc <= 2 pi (rad)");
  // tem::MappingOptions::Validate, a field two keys down
  const std::string modelling = yaml.substr(yaml.find("modelling:"));
  EXPECT_EQ(ErrorOf(std::string(kMinimal) + modelling),
            "bad.yaml:11:27: modelling.mapping.drift.rotation_per_metre: 2 is "
            "not allowed; expected 0 <= rotation_per_metre <= 1 (rad/m)");
  // tem::TemOptions::Validate, on the line of lambda, not of tem
  const std::string tem = modelling.substr(modelling.find("  tem:"));
  EXPECT_EQ(ErrorOf(std::string(kMinimal) + "modelling:\n" + tem),
            "bad.yaml:11:13: modelling.tem.lambda: 0.5 is not allowed; "
            "expected 1 < lambda <= 20 (Eq. 2)");
  // sim::PlacementPose owns the start's gripper
  ExpectErrorAt(R"(truss:
  members:
    - {id: m0, a: [0, 0, 0.5], b: [1.5, 0, 0.5], radius: 0.03}
robot:
  start:
    member: m0
    gripper: 3
goal:
  point: [1.0, 0, 0.5]
)",
                7, "robot.start.gripper");
}

TEST(ParseScenario, NamesTheDefaultThatBreaksARuleWithAGivenValue) {
  // radius_min above the default radius_max: the message names radius_max
  // (where it would go) and says it was not given
  EXPECT_EQ(ErrorOf(std::string(kMinimal) +
                    "modelling:\n  initial:\n    radius_min: 0.05\n"),
            "bad.yaml:10:5: modelling.initial.radius_max: 0.045 is not "
            "allowed; expected radius_max > radius_min = 0.05 (m) (not given, "
            "so this is the default)");
}

TEST(ParseScenario, RejectsPosesThatDoNotMatch) {
  // poses without type poses, and a frame count that disagrees with them
  ExpectErrorAt(std::string(kMinimal) + R"(sensor:
  trajectory:
    poses: [{position: [0, -2, 1], look_at: [0, 0, 1]}]
)",
                10, "sensor.trajectory.poses");
  ExpectErrorAt(std::string(kMinimal) + R"(sensor:
  trajectory:
    type: poses
    frames: 3
    poses: [{position: [0, -2, 1], look_at: [0, 0, 1]}]
)",
                11, "sensor.trajectory.frames");
}

TEST(ParseScenario, RejectsMembersTogetherWithGenerator) {
  const std::string yaml = R"(truss:
  members:
    - {id: m0, a: [0, 0, 0.5], b: [1.5, 0, 0.5], radius: 0.03}
  generator:
    type: random
)";
  ExpectErrorAt(yaml, 5, "truss.generator");
  EXPECT_TRUE(
      Contains(ErrorOf(yaml), "not allowed together with truss.members"));
}

TEST(ParseScenario, PointsGeneratorErrorsAtTheirKey) {
  const std::string yaml = R"(truss:
  generator:
    type: random
    members: 12
    spacing: 0.5
)";
  EXPECT_EQ(
      ErrorOf(yaml),
      "bad.yaml:5:14: truss.generator.spacing: 0.5 is not allowed; expected "
      "a number in [1, 2.4] (metres)");
  // a key of another generator type is unknown here
  ExpectErrorAt("truss:\n  generator:\n    type: random\n    rungs: 3\n", 4,
                "truss.generator.rungs");
  ExpectErrorAt("truss:\n  generator:\n    type: pyramid\n", 3,
                "truss.generator.type");
  // the generators' own choices point at their keys too
  ExpectErrorAt("truss:\n  generator:\n    type: tower\n    bracing: x\n", 4,
                "truss.generator.bracing");
  ExpectErrorAt("truss:\n  generator:\n    type: girder\n    lifts: 2\n", 4,
                "truss.generator.lifts");
}

TEST(LoadScenario, NamesFileAndLineOfFixture) {
  const std::string path =
      std::string(CLIMB_SOURCE_DIR) + "/tests/scenarios/data/bad_radius.yaml";
  try {
    LoadScenario(path);
    FAIL() << "no ScenarioError";
  } catch (const ScenarioError& e) {
    EXPECT_EQ(std::string(e.what()),
              path +
                  ":7:15: truss.members[2].radius: -0.01 is not allowed; "
                  "expected a number > 0 (metres)");
  }
}

TEST(LoadScenario, RejectsMissingFile) {
  try {
    LoadScenario("no/such/scenario.yaml");
    FAIL() << "no ScenarioError";
  } catch (const ScenarioError& e) {
    EXPECT_EQ(std::string(e.what()),
              "cannot open scenario file 'no/such/scenario.yaml'");
  }
}

TEST(ScenarioReadme, MinimalExampleLoads) {
  // the first ```yaml block of scenarios/README.md
  std::ifstream in(std::string(CLIMB_SOURCE_DIR) + "/scenarios/README.md");
  std::stringstream text;
  text << in.rdbuf();
  const std::string readme = text.str();
  const size_t begin = readme.find("```yaml\n");
  ASSERT_NE(begin, std::string::npos);
  const size_t end = readme.find("```", begin + 8);
  ASSERT_NE(end, std::string::npos);
  const Scenario sc =
      ParseScenario(readme.substr(begin + 8, end - begin - 8), "README.md");
  EXPECT_NEAR(sc.truss.members[0].Length(), 1.5, 1e-12);
}

// -------------------------------------------------- shipped scenarios ----

// member i's ends are at linker k when they lie within its bounding sphere
// (plus a centimetre); members sharing a linker are one transfer apart
std::vector<int> TransfersFrom(const models::Truss& truss, size_t start) {
  auto at = [&](size_t i, const models::Linker& l) {
    const double reach = l.BoundingRadius() + 0.01;
    return (truss.members[i].a - l.position).norm() <= reach ||
           (truss.members[i].b - l.position).norm() <= reach;
  };
  std::vector<int> hops(truss.members.size(), -1);
  hops[start] = 0;
  std::queue<size_t> open;
  open.push(start);
  while (!open.empty()) {
    const size_t i = open.front();
    open.pop();
    for (size_t j = 0; j < truss.members.size(); ++j) {
      if (hops[j] >= 0) continue;
      for (const auto& l : truss.linkers) {
        if (at(i, l) && at(j, l)) {
          hops[j] = hops[i] + 1;
          open.push(j);
          break;
        }
      }
    }
  }
  return hops;
}

std::vector<std::string> ShippedScenarios() {
  std::vector<std::string> paths;
  const std::filesystem::path dir =
      std::filesystem::path(CLIMB_SOURCE_DIR) / "scenarios";
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().extension() == ".yaml")
      paths.push_back(entry.path().string());
  }
  std::sort(paths.begin(), paths.end());
  return paths;
}

TEST(ShippedScenarios, LoadAndStartClearOfTheTruss) {
  const std::vector<std::string> paths = ShippedScenarios();
  ASSERT_GE(paths.size(), 5u);
  const models::ClimbotParams robot;
  for (const std::string& path : paths) {
    SCOPED_TRACE(path);
    Scenario sc;
    ASSERT_NO_THROW(sc = LoadScenario(path));
    const models::Truss& truss = sc.truss;
    EXPECT_NO_THROW(models::ValidateTruss(truss));

    // the straight robot from the holding grasp centre out along the grasp
    // frame's z for StraightLength() stays 5 cm clear of every other member
    // and above the ground
    const models::Member& held = truss.MemberById(sc.start.member);
    const Eigen::Isometry3d X_WG =
        models::GraspFrame(held, sc.start.s, sc.start.angle);
    for (int k = 0; k <= 50; ++k) {
      const Eigen::Vector3d p_WQ =
          X_WG * Eigen::Vector3d(0, 0, robot.StraightLength() * k / 50.0);
      EXPECT_GT(p_WQ.z(), truss.ground_height + 0.05);
      for (const models::Member& m : truss.members) {
        if (m.id == held.id) continue;
        EXPECT_GT(models::DistanceToAxis(p_WQ, m), m.radius + 0.05)
            << "robot point " << p_WQ.transpose() << " hits " << m.id;
      }
    }

    // the goal lies on a member at least two transfers from the start
    size_t goal_member = truss.members.size();
    for (size_t i = 0; i < truss.members.size(); ++i) {
      const auto& m = truss.members[i];
      if (models::DistanceToAxis(sc.goal.point, m) < 1e-9) {
        goal_member = i;
      }
    }
    ASSERT_LT(goal_member, truss.members.size()) << "goal is on no member axis";
    const auto hops = TransfersFrom(truss, *truss.FindMember(sc.start.member));
    EXPECT_GE(hops[goal_member], 2);
    // every member reachable, every pole graspable, every linker off the ground
    for (size_t i = 0; i < truss.members.size(); ++i) {
      EXPECT_GE(hops[i], 0) << truss.members[i].id << " is not connected";
      EXPECT_GE(2 * truss.members[i].radius, robot.min_pole_diameter);
      EXPECT_LE(2 * truss.members[i].radius, robot.max_pole_diameter);
    }
    for (const auto& l : truss.linkers) {
      EXPECT_GT(l.position.z() - l.size.z(), truss.ground_height);
    }
    EXPECT_TRUE(sc.sensor.noise.enabled);
  }
}

// exp1 and exp2: lab trusses of 5 and 7 poles, 1.2–2.5 m long, 40–80 mm
// thick, one of them crossing 0.2–0.3 m in front (−y) of another
void ExpectLabTruss(const std::string& name, size_t members) {
  SCOPED_TRACE(name);
  const Scenario sc = LoadScenario(std::string(CLIMB_SOURCE_DIR) +
                                   "/scenarios/" + name + ".yaml");
  const models::Truss& truss = sc.truss;
  ASSERT_EQ(truss.members.size(), members);
  for (const auto& m : truss.members) {
    EXPECT_GE(m.Length(), 1.2) << m.id;
    EXPECT_LE(m.Length(), 2.5) << m.id;
    EXPECT_GE(m.radius, 0.02) << m.id;
    EXPECT_LE(m.radius, 0.04) << m.id;
  }
  EXPECT_GE(truss.linkers.size(), 4u);
  EXPECT_EQ(truss.ground_height, 0.0);
  bool crossing = false;
  for (const auto& m : truss.members) {
    for (const auto& n : truss.members) {
      double s = 0, t = 0;
      const double d = models::SegmentDistance(m.a, m.b, n.a, n.b, &s, &t);
      const bool interior = s > 0.2 && s < 0.8 && t > 0.2 && t < 0.8;
      const double dy =
          (n.a + t * (n.b - n.a)).y() - (m.a + s * (m.b - m.a)).y();
      if (interior && d >= 0.2 && d <= 0.3 && dy > 0.15) crossing = true;
    }
  }
  EXPECT_TRUE(crossing) << "no member crosses 0.2–0.3 m in front of another";
  EXPECT_EQ(sc.sensor.trajectory.type, "orbit");
  EXPECT_EQ(sc.sensor.trajectory.frames, 30);
  EXPECT_NEAR(sc.sensor.trajectory.radius, 2.5, 0.3);
  EXPECT_EQ(sc.sensor.noise.model, "kinect2");
}

TEST(ShippedScenarios, Exp1IsAFivePoleLabTruss) { ExpectLabTruss("exp1", 5); }
TEST(ShippedScenarios, Exp2IsASevenPoleLabTruss) { ExpectLabTruss("exp2", 7); }

TEST(ShippedScenarios, RandomUsesTwelveMembersAndAnExplicitSeed) {
  const Scenario sc =
      LoadScenario(std::string(CLIMB_SOURCE_DIR) + "/scenarios/random.yaml");
  EXPECT_TRUE(sc.generated);
  EXPECT_EQ(sc.generator.type, "random");
  EXPECT_EQ(sc.generator.seed, 7u);
  EXPECT_EQ(sc.truss.members.size(), 12u);
}

}  // namespace
}  // namespace climb::scenarios

namespace climb::scenarios {
namespace {

TEST(ParseModelling, ReadsTheScenarioSectionAndChecksIt) {
  const Scenario sc = ParseScenario(std::string(kMinimal) + R"(modelling:
  mapping: {leaf: 0.01, poses: odometry, drift: {translation_per_metre: 0.05}, icp: true, fusion: voxel, outlier_range_aware: true}
  initial: {radius_min: 0.02, normal_neighbours: 25, cylinder_shape_fits: false}
  tem: {lambda: 3.0, epsilon: 0.4, repeat_gap_rule: false, joint_reach: 0.2,
        drop_doubled: false, split_distance: 0.08}
  evaluation: {max_distance: 0.08, visible_end_margin: 0.05}
)",
                                    "m.yaml");
  EXPECT_DOUBLE_EQ(sc.modelling.mapping.leaf, 0.01);
  EXPECT_EQ(sc.modelling.mapping.poses, tem::PoseSource::kOdometry);
  EXPECT_DOUBLE_EQ(sc.modelling.mapping.drift.translation_per_metre, 0.05);
  EXPECT_TRUE(sc.modelling.mapping.icp);
  EXPECT_TRUE(sc.modelling.mapping.outlier_range_aware);
  EXPECT_DOUBLE_EQ(sc.modelling.initial.radius_min, 0.02);
  EXPECT_EQ(sc.modelling.initial.normal_neighbours, 25);
  EXPECT_FALSE(sc.modelling.initial.cylinder_shape_fits);
  EXPECT_DOUBLE_EQ(sc.modelling.tem.lambda, 3.0);
  EXPECT_DOUBLE_EQ(sc.modelling.tem.epsilon, 0.4);
  EXPECT_FALSE(sc.modelling.tem.repeat_gap_rule);
  EXPECT_DOUBLE_EQ(sc.modelling.tem.joint_reach, 0.2);
  EXPECT_FALSE(sc.modelling.tem.drop_doubled);
  EXPECT_DOUBLE_EQ(sc.modelling.tem.split_distance, 0.08);
  EXPECT_DOUBLE_EQ(sc.modelling.evaluation.max_distance, 0.08);
  EXPECT_DOUBLE_EQ(sc.modelling.evaluation.visible_end_margin, 0.05);
  // untouched fields keep their defaults
  EXPECT_DOUBLE_EQ(sc.modelling.tem.merge_gap, tem::TemOptions{}.merge_gap);

  ExpectErrorAt(std::string(kMinimal) + "modelling:\n  tem: {lamda: 2}\n", 9,
                "modelling.tem.lamda");
  ExpectErrorAt(std::string(kMinimal) + "modelling:\n  tem: {lambda: 0.5}\n", 9,
                "modelling.tem.lambda");
  ExpectErrorAt(
      std::string(kMinimal) + "modelling:\n  tem: {joint_reach: -0.1}\n", 9,
      "modelling.tem.joint_reach");
  ExpectErrorAt(
      std::string(kMinimal) + "modelling:\n  tem: {split_distance: 1.5}\n", 9,
      "modelling.tem.split_distance");
  ExpectErrorAt(std::string(kMinimal) +
                    "modelling:\n  evaluation: {visible_end_margin: -0.1}\n",
                9, "modelling.evaluation.visible_end_margin");
  ExpectErrorAt(std::string(kMinimal) + "modelling:\n  mapping: {poses: gps}\n",
                9, "modelling.mapping.poses");
  ExpectErrorAt(
      std::string(kMinimal) + "modelling:\n  mapping: {fusion: mesh}\n", 9,
      "modelling.mapping.fusion");
  // a truncation of less than two voxels leaves no zero crossing to find
  ExpectErrorAt(std::string(kMinimal) +
                    "modelling:\n  mapping: {fusion: tsdf, tsdf_truncation: "
                    "0.005}\n",
                9, "modelling.mapping.tsdf_truncation");
  const Scenario tsdf = ParseScenario(
      std::string(kMinimal) +
          "modelling:\n  mapping: {fusion: tsdf, tsdf_truncation: 0.03}\n",
      "t.yaml");
  EXPECT_EQ(tsdf.modelling.mapping.fusion, tem::Fusion::kTsdf);
  EXPECT_DOUBLE_EQ(tsdf.modelling.mapping.tsdf_truncation, 0.03);
  const Scenario estimated = ParseScenario(
      std::string(kMinimal) +
          "modelling:\n  mapping: {poses: estimated, odometry_window: 4, "
          "keyframe_interval: 3, loop_distance: 0.5, loop_angle: 0.2, "
          "odometry_depth_diff: 0.03, refinement_rounds: 3, refinement_leaf: "
          "0.01, refinement_distance: 0.05}\n",
      "t.yaml");
  const tem::MappingOptions& m = estimated.modelling.mapping;
  EXPECT_EQ(m.poses, tem::PoseSource::kEstimated);
  EXPECT_EQ(m.odometry_window, 4);
  EXPECT_EQ(m.keyframe_interval, 3);
  EXPECT_DOUBLE_EQ(m.loop_distance, 0.5);
  EXPECT_DOUBLE_EQ(m.loop_angle, 0.2);
  EXPECT_DOUBLE_EQ(m.odometry_depth_diff, 0.03);
  EXPECT_EQ(m.refinement_rounds, 3);
  EXPECT_DOUBLE_EQ(m.refinement_leaf, 0.01);
  EXPECT_DOUBLE_EQ(m.refinement_distance, 0.05);
  ExpectErrorAt(std::string(kMinimal) +
                    "modelling:\n  mapping: {poses: estimated, icp: true}\n",
                9, "modelling.mapping.icp");
  ExpectErrorAt(
      std::string(kMinimal) + "modelling:\n  mapping: {odometry_window: 0}\n",
      9, "modelling.mapping.odometry_window");
  ExpectErrorAt(
      std::string(kMinimal) + "modelling:\n  mapping: {refinement_leaf: 0.5}\n",
      9, "modelling.mapping.refinement_leaf");
  ExpectErrorAt(
      std::string(kMinimal) + "modelling:\n  initial:\n    radius_min: 0.05\n",
      10, "modelling.initial.radius_max");
}

TEST(ParseModelling, ConfigFileHasTheSameSections) {
  const ModellingConfig c =
      ParseModellingConfig("tem:\n  min_gap: 0.03\n", "tem.yaml");
  EXPECT_DOUBLE_EQ(c.tem.min_gap, 0.03);
  try {
    ParseModellingConfig("tem:\n  min_gap: 0.03\nplanner: {}\n", "tem.yaml");
    FAIL();
  } catch (const ScenarioError& e) {
    EXPECT_TRUE(Contains(e.what(), "tem.yaml:3:1: planner: unknown key"))
        << e.what();
  }
}

}  // namespace
}  // namespace climb::scenarios
