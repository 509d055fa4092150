#include "sensors/renderer.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "sim/scene.h"

namespace climb::sensors {
namespace {

using models::CameraIntrinsics;

// A truss with three members in front of the camera, no robot.
models::Truss ThreeMembers() {
  models::Truss t;
  t.members.push_back({"m0", {-0.6, 0, 0.2}, {-0.6, 0, 2.0}, 0.03});
  t.members.push_back({"m1", {0.6, 0, 0.2}, {0.6, 0, 2.0}, 0.02});
  t.members.push_back({"m2", {-1.0, -0.3, 1.1}, {1.0, -0.3, 1.1}, 0.025});
  t.linkers.push_back(
      {"l0", {0, 0.3, 1.8}, models::LinkerShape::kBox, {0.05, 0.05, 0.05}});
  return t;
}

sim::World MakeWorld(const models::Truss& truss) {
  sim::SceneOptions o;
  o.include_robot = false;
  return sim::World(sim::BuildScene(truss, models::RobotPlacement{}, o));
}

// Distance from p_W to the nearest surface of the truss or the ground.
double SurfaceDistance(const models::Truss& t, const Eigen::Vector3d& p) {
  double best = std::abs(p.z() - t.ground_height);
  for (const auto& m : t.members) {
    const Eigen::Vector3d u = m.Direction();
    const double s = (p - m.a).dot(u);
    const double radial = (p - m.a - s * u).norm();
    if (s >= 0 && s <= m.Length())
      best = std::min(best, std::abs(radial - m.radius));
  }
  for (const auto& l : t.linkers) {
    const Eigen::Vector3d d = (p - l.position).cwiseAbs() - l.size;
    best = std::min(best,
                    std::abs(d.maxCoeff()));  // on a face: one coordinate at 0
  }
  return best;
}

TEST(Renderer, PlaneAtKnownDistanceReadsWithinAMillimetre) {
  models::Truss empty;
  empty.ground_height = 0.0;
  sim::World world = MakeWorld(empty);
  Renderer renderer(world);
  EXPECT_FALSE(renderer.gl_renderer().empty());
  const CameraIntrinsics K =
      CameraIntrinsics::FromFovy(512, 424, 60.0 * M_PI / 180);
  for (const double h : {0.8, 1.5, 3.0}) {
    // looking straight down: z along the optical axis is h at every pixel
    const Eigen::Isometry3d X_WO = models::LookAtOptical(
        Eigen::Vector3d(0, 0, h), Eigen::Vector3d(0, 0, 0));
    const models::DepthImage depth = renderer.RenderDepth(world, X_WO, K);
    ASSERT_EQ(depth.width, 512);
    ASSERT_EQ(depth.height, 424);
    double worst = 0;
    for (float z : depth.depth) worst = std::max(worst, std::abs(z - h));
    // the bound; 24-bit depth resolves ~z²/(near·2^24) ≈ 1e-5 m here
    EXPECT_LT(worst, 1e-3) << "h = " << h;
  }
}

TEST(Renderer, BackProjectedPixelsLieOnTrueSurfaces) {
  const models::Truss truss = ThreeMembers();
  sim::World world = MakeWorld(truss);
  Renderer renderer(world);
  // off-centre principal point, to exercise the frustum offset
  CameraIntrinsics K = CameraIntrinsics::FromFovy(320, 240, 1.0);
  K.cx += 17.0;
  K.cy -= 9.0;
  const Eigen::Isometry3d X_WO = models::LookAtOptical(
      Eigen::Vector3d(0.4, -2.5, 1.6), Eigen::Vector3d(0, 0, 1.0));
  const models::DepthImage depth = renderer.RenderDepth(world, X_WO, K);
  std::vector<double> d;
  for (int v = 0; v < K.height; ++v) {
    for (int u = 0; u < K.width; ++u) {
      const float z = depth.at(u, v);
      if (z <= 0) continue;
      d.push_back(SurfaceDistance(truss, X_WO * (z * K.Ray(u, v))));
    }
  }
  ASSERT_GT(d.size(), 1000u);
  std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
  // depth scale, intrinsics, row order and pose together: a flipped row or
  // a half-pixel error moves points by centimetres. (Measured: 0.03 mm; with
  // MuJoCo's default 4x multisampling the resolved depth was 5 mm off.)
  EXPECT_LT(d[d.size() / 2], 2e-3);
}

TEST(Renderer, LabelsNameTheMemberAtThePixel) {
  const models::Truss truss = ThreeMembers();
  sim::World world = MakeWorld(truss);
  Renderer renderer(world);
  const CameraIntrinsics K = CameraIntrinsics::FromFovy(160, 120, 1.0);
  // look straight at m1 (index 1), then at the ground
  const Eigen::Isometry3d at_m1 = models::LookAtOptical(
      Eigen::Vector3d(0.6, -2.0, 1.5), Eigen::Vector3d(0.6, 0, 1.5));
  const models::LabelImage labels = renderer.RenderLabels(world, at_m1, K);
  EXPECT_EQ(labels.label[60 * 160 + 80], 2);  // member index 1 + 1
  const Eigen::Isometry3d down =
      models::LookAtOptical(Eigen::Vector3d(3, 3, 1), Eigen::Vector3d(3, 3, 0));
  EXPECT_EQ(renderer.RenderLabels(world, down, K).label[60 * 160 + 80],
            kLabelGround);
  // and m2 crosses in front of m0 at x = −0.6, z = 1.1
  const Eigen::Isometry3d at_cross = models::LookAtOptical(
      Eigen::Vector3d(-0.6, -2.0, 1.1), Eigen::Vector3d(-0.6, 0, 1.1));
  EXPECT_EQ(renderer.RenderLabels(world, at_cross, K).label[60 * 160 + 80], 3);
}

TEST(Renderer, TextOverlayChangesOnlyTheTopLeftCorner) {
  sim::World world = MakeWorld(ThreeMembers());
  Renderer renderer(world);
  const CameraIntrinsics K = CameraIntrinsics::FromFovy(320, 240, 1.0);
  const Eigen::Isometry3d X_WO = models::LookAtOptical(
      Eigen::Vector3d(0, -3.0, 1.5), Eigen::Vector3d(0, 0, 1.1));
  const models::RgbImage plain = renderer.RenderRgb(world, X_WO, K);
  const TextOverlay text{"time\nstep", "12.34 s\n3 of 5"};
  const models::RgbImage captioned = renderer.RenderRgb(world, X_WO, K, &text);
  // pixels that changed, and the box around them (image rows top-down)
  int changed = 0, max_u = -1, max_v = -1;
  for (int v = 0; v < K.height; ++v) {
    for (int u = 0; u < K.width; ++u) {
      const size_t i = (static_cast<size_t>(v) * K.width + u) * 3;
      if (std::equal(plain.rgb.begin() + i, plain.rgb.begin() + i + 3,
                     captioned.rgb.begin() + i))
        continue;
      ++changed;
      max_u = std::max(max_u, u);
      max_v = std::max(max_v, v);
    }
  }
  // two lines of MuJoCo's 100% font (about 15 px high) on a box a few
  // dozen pixels wide: within the top-left quarter, and more than a stray
  // pixel or two (the text is drawn at all)
  EXPECT_GT(changed, 200);
  EXPECT_LT(max_u, K.width / 2);
  EXPECT_LT(max_v, K.height / 2);
  // the same caption draws the same pixels
  EXPECT_EQ(renderer.RenderRgb(world, X_WO, K, &text).rgb, captioned.rgb);
}

TEST(Renderer, RejectsImagesLargerThanTheOffscreenBuffer) {
  sim::World world = MakeWorld(ThreeMembers());
  Renderer renderer(world);
  const CameraIntrinsics K =
      CameraIntrinsics::FromFovy(renderer.max_width() + 1, 100, 1.0);
  try {
    renderer.RenderDepth(world, Eigen::Isometry3d::Identity(), K);
    FAIL();
  } catch (const RenderError& e) {
    EXPECT_NE(std::string(e.what()).find("larger than the off-screen buffer"),
              std::string::npos)
        << e.what();
  }
}

TEST(Renderer, NoEglInTheProcess) {
  // MuJoCo's GL loader would prefer EGL's symbols and fail (platform-notes)
  sim::World world = MakeWorld(ThreeMembers());
  Renderer renderer(world);
  renderer.RenderDepth(world, Eigen::Isometry3d::Identity(),
                       CameraIntrinsics::FromFovy(64, 48, 1.0));
  EXPECT_TRUE(LoadedLibraries("libEGL").empty())
      << LoadedLibraries("libEGL").front();
  EXPECT_FALSE(LoadedLibraries("libOSMesa").empty());
}

}  // namespace
}  // namespace climb::sensors
