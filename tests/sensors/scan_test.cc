#include "sensors/scan.h"

#include <gtest/gtest.h>

#include <chrono>
#include <stdexcept>
#include <thread>

#include "models/check.h"
#include "sensors/dataset.h"
#include "sim/scene.h"

namespace climb::sensors {
namespace {

models::Truss Frame() {
  models::Truss t;
  t.members.push_back({"m0", {0, 0, 0.2}, {0, 0, 2.0}, 0.025});
  t.members.push_back({"m1", {1.2, 0, 0.2}, {1.2, 0, 2.0}, 0.025});
  return t;
}

ScanOptions SmallOrbit() {
  ScanOptions o;
  o.sensor.camera.width = 128;
  o.sensor.camera.height = 106;
  o.sensor.trajectory.type = "orbit";
  o.sensor.trajectory.target = Eigen::Vector3d(0.6, 0, 1.0);
  o.sensor.trajectory.frames = 4;
  return o;
}

TEST(TrajectoryPoses, OrbitLooksAtTheTargetFromTheRadius) {
  SensorTrajectory t;
  t.target = Eigen::Vector3d(1, 2, 1);
  t.radius = 2.0;
  t.height = 1.5;
  t.arc_start = 0.0;
  t.arc = M_PI / 2;
  t.frames = 3;
  const auto poses = TrajectoryPoses(t);
  ASSERT_EQ(poses.size(), 3u);
  EXPECT_TRUE(poses[0].translation().isApprox(Eigen::Vector3d(3, 2, 1.5)));
  EXPECT_TRUE(poses[2].translation().isApprox(Eigen::Vector3d(1, 4, 1.5)));
  for (const auto& X : poses) {
    const Eigen::Vector3d to_target = (t.target - X.translation()).normalized();
    EXPECT_TRUE(X.linear().col(2).isApprox(to_target, 1e-12));
  }
}

TEST(ValidateTrajectory, OwnsTheRangesOfTheScenarioKeys) {
  EXPECT_NO_THROW(ValidateTrajectory(SensorTrajectory{}));
  // the field, its value and the rule, for a library caller as for the
  // scenario loader (which points at the key of the field)
  SensorTrajectory t;
  t.arc = 7;
  try {
    ValidateTrajectory(t);
    FAIL() << "no FieldError";
  } catch (const models::FieldError& e) {
    EXPECT_EQ(e.field(), "arc");
    EXPECT_STREQ(e.what(),
                 "sensor.trajectory.arc = 7 is not allowed; expected -2 pi "
                 "<= arc <= 2 pi (rad)");
  }
  t = SensorTrajectory{};
  t.frames = 0;
  EXPECT_THROW(TrajectoryPoses(t), models::FieldError);
  t = SensorTrajectory{};
  t.radius = 0;
  EXPECT_THROW(TrajectoryPoses(t), models::FieldError);
  t = SensorTrajectory{};
  t.gripper = 3;
  EXPECT_THROW(ValidateTrajectory(t), models::FieldError);
}

TEST(TrajectoryPoses, EmptyTrajectoryIsAClearError) {
  SensorTrajectory t;
  t.type = "poses";
  try {
    TrajectoryPoses(t);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("no poses"), std::string::npos)
        << e.what();
  }
}

TEST(DropRobotPixels, ClearsOnlyTheRobotsReturns) {
  // labels: background, member 3, linker 0, ground, robot body 7, robot's
  // last id, "other"; only the two robot pixels lose their depth (the one
  // without a return is not counted)
  models::LabelImage mask{
      4,
      2,
      {0, 4, kLabelLinkerBase, kLabelGround, kLabelRobotBase + 7,
       kLabelRobotBase + 9999, kLabelOther, kLabelRobotBase}};
  models::DepthImage depth(4, 2);
  for (float& z : depth.depth) z = 1.5f;
  depth.depth[7] = 0.0f;
  EXPECT_EQ(DropRobotPixels(mask, &depth), 2u);
  const std::vector<float> expected{1.5f, 1.5f, 1.5f, 1.5f,
                                    0.0f, 0.0f, 1.5f, 0.0f};
  EXPECT_EQ(depth.depth, expected);
  models::DepthImage small(2, 2);
  EXPECT_THROW(DropRobotPixels(mask, &small), std::invalid_argument);
}

TEST(Scan, SameSeedGivesIdenticalPngBytes) {
  sim::World world(sim::BuildScene(Frame(), {"m0", 1.0, M_PI / 2, 1}));
  Renderer renderer(world);
  auto run = [&](std::uint64_t seed) {
    std::vector<std::vector<std::uint8_t>> pngs;
    ScanOptions o = SmallOrbit();
    o.seed = seed;
    const ScanSummary s = Scan(
        world, renderer, Frame(), o,
        [&](const ScanFrame& f) { pngs.push_back(EncodeDepthPng(f.depth)); });
    EXPECT_EQ(s.frames, 4);
    EXPECT_EQ(s.frames_seeing_truss, 4);
    EXPECT_TRUE(s.warnings.empty());
    return pngs;
  };
  const auto a = run(5), b = run(5), c = run(6);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
}

TEST(Scan, EachFrameReachesTheSinkInOrderWithItsOwnDepth) {
  // frames are noised and handed over on a worker while the next renders;
  // a slow sink makes every frame overlap the next one's rendering. Each
  // must still be exactly the frame its pose and index give when made alone.
  sim::World world(sim::BuildScene(Frame(), {"m0", 1.0, M_PI / 2, 1}));
  Renderer renderer(world);
  ScanOptions o = SmallOrbit();
  o.sensor.trajectory.frames = 6;
  std::vector<ScanFrame> got;
  Scan(world, renderer, Frame(), o, [&](const ScanFrame& f) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    got.push_back(f);
  });
  ASSERT_EQ(got.size(), 6u);
  const models::CameraIntrinsics K = Intrinsics(o.sensor.camera);
  const auto poses = TrajectoryPoses(o.sensor.trajectory);
  const auto& cam = o.sensor.camera;
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(got[i].index, i);
    EXPECT_TRUE(got[i].X_WO.isApprox(poses[i], 1e-12));
    models::DepthImage clean = renderer.RenderDepth(world, poses[i], K);
    ApplyRangeLimits(&clean, cam.min_range, cam.max_range);
    models::DepthImage alone = ApplyNoise(clean, K, o.sensor.noise, o.seed, i);
    ApplyRangeLimits(&alone, cam.min_range, cam.max_range);
    EXPECT_EQ(got[i].depth.depth, alone.depth) << "frame " << i;
  }
}

TEST(Scan, AnErrorInTheSinkEndsTheScanAndReachesTheCaller) {
  sim::World world(sim::BuildScene(Frame(), {"m0", 1.0, M_PI / 2, 1}));
  Renderer renderer(world);
  int calls = 0;
  try {
    Scan(world, renderer, Frame(), SmallOrbit(), [&](const ScanFrame& f) {
      ++calls;
      if (f.index == 1) throw std::runtime_error("disk full");
    });
    FAIL() << "the sink's error was lost";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "disk full");
  }
  // frame 2 may have rendered meanwhile, but no frame after the failure
  // reaches the sink
  EXPECT_EQ(calls, 2);
}

TEST(Scan, WarnsWhenTheCameraNeverSeesTheTruss) {
  sim::World world(sim::BuildScene(Frame(), {"m0", 1.0, M_PI / 2, 1}));
  Renderer renderer(world);
  ScanOptions o = SmallOrbit();
  o.sensor.trajectory.target = Eigen::Vector3d(30, 30, 1.0);  // far away
  const ScanSummary s =
      Scan(world, renderer, Frame(), o, [](const ScanFrame&) {});
  EXPECT_EQ(s.frames_seeing_truss, 0);
  ASSERT_EQ(s.warnings.size(), 1u);
  EXPECT_NE(s.warnings[0].find("never sees the truss"), std::string::npos);
}

TEST(Scan, RejectsAnImageLargerThanTheOffscreenBuffer) {
  sim::World world(sim::BuildScene(Frame(), {"m0", 1.0, M_PI / 2, 1}));
  Renderer renderer(world);
  ScanOptions o = SmallOrbit();
  o.sensor.camera.width = renderer.max_width() + 16;
  EXPECT_THROW(Scan(world, renderer, Frame(), o, [](const ScanFrame&) {}),
               RenderError);
}

TEST(Scan, EyeInHandPosesComeFromTheSimulatedGripper) {
  sim::World world(sim::BuildScene(Frame(), {"m0", 1.0, M_PI / 2, 1}));
  Renderer renderer(world);
  ScanOptions o = SmallOrbit();
  o.sensor.trajectory.type = "eye_in_hand";
  o.sensor.trajectory.gripper = 2;
  o.sensor.trajectory.arc_start = -0.4;
  o.sensor.trajectory.arc = 0.8;
  o.sensor.trajectory.frames = 3;
  std::vector<Eigen::Isometry3d> poses;
  // the sink runs while the robot moves on to the next frame, so only the
  // last frame's gripper pose is the world's after the scan
  Scan(world, renderer, Frame(), o,
       [&](const ScanFrame& f) { poses.push_back(f.X_WO); });
  ASSERT_EQ(poses.size(), 3u);
  EXPECT_TRUE(
      poses.back().isApprox(world.GraspPose(2) * EyeInHandMount(), 1e-12));
  // the sweep moved the camera between frames (0.4 rad about i1)
  EXPECT_GT((poses[0].translation() - poses[2].translation()).norm(), 0.1);
  // the gripper holding the robot cannot carry the camera
  o.sensor.trajectory.gripper = 1;
  EXPECT_THROW(Scan(world, renderer, Frame(), o, [](const ScanFrame&) {}),
               std::invalid_argument);
}

}  // namespace
}  // namespace climb::sensors
