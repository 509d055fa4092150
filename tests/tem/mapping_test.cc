#include "tem/mapping.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <utility>

namespace climb::tem {
namespace {

// Depth images ray-cast analytically against a corner of three planes
// (ground z = 0, walls x = 2 and y = 2) and a ball: enough structure for
// ICP to constrain all six degrees of freedom.
struct Scene {
  Eigen::Vector3d ball{1.0, 1.0, 0.5};
  double ball_radius{0.3};

  // distance along the unit ray from p, or +inf
  double Cast(const Eigen::Vector3d& p, const Eigen::Vector3d& d) const {
    double best = std::numeric_limits<double>::infinity();
    const auto plane = [&](int axis, double at) {
      if (std::abs(d[axis]) < 1e-12) return;
      const double t = (at - p[axis]) / d[axis];
      if (t > 0) best = std::min(best, t);
    };
    plane(2, 0.0);
    plane(0, 2.0);
    plane(1, 2.0);
    const Eigen::Vector3d f = p - ball;
    const double b = f.dot(d), c = f.squaredNorm() - ball_radius * ball_radius;
    const double disc = b * b - c;
    if (disc >= 0) {
      const double t = -b - std::sqrt(disc);
      if (t > 0) best = std::min(best, t);
    }
    return best;
  }

  models::DepthImage Render(const models::CameraIntrinsics& K,
                            const Eigen::Isometry3d& X_WO) const {
    models::DepthImage depth(K.width, K.height);
    for (int v = 0; v < K.height; ++v) {
      for (int u = 0; u < K.width; ++u) {
        const Eigen::Vector3d ray_O = K.Ray(u, v);
        const Eigen::Vector3d d_W = (X_WO.linear() * ray_O).normalized();
        const double t = Cast(X_WO.translation(), d_W);
        // depth is z in O: range · cos(angle to the optical axis)
        if (std::isfinite(t)) depth.at(u, v) = float(t / ray_O.norm());
      }
    }
    return depth;
  }

  // a smooth grey texture on every surface (sines of the world position,
  // ~8 grey levels per pixel), for the photometric term of RGB-D odometry
  models::RgbImage RenderRgb(const models::CameraIntrinsics& K,
                             const Eigen::Isometry3d& X_WO) const {
    models::RgbImage rgb{K.width, K.height, {}};
    rgb.rgb.resize(size_t(3) * K.width * K.height, 0);
    for (int v = 0; v < K.height; ++v) {
      for (int u = 0; u < K.width; ++u) {
        const Eigen::Vector3d d_W = (X_WO.linear() * K.Ray(u, v)).normalized();
        const double t = Cast(X_WO.translation(), d_W);
        if (!std::isfinite(t)) continue;
        const Eigen::Vector3d q = X_WO.translation() + t * d_W;
        const double g =
            128 + 40 * (std::sin(11 * q.x()) + std::sin(13 * q.y()) +
                        std::sin(17 * q.z()));
        const auto c = static_cast<std::uint8_t>(std::clamp(g, 0.0, 255.0));
        for (int k = 0; k < 3; ++k)
          rgb.rgb[3 * (size_t(v) * K.width + u) + k] = c;
      }
    }
    return rgb;
  }
};

models::CameraIntrinsics SmallCamera() {
  return models::CameraIntrinsics::FromFovy(128, 106, 1.0472);
}

// poses on an arc around the ball, looking at it
std::vector<Eigen::Isometry3d> Arc(int n) {
  std::vector<Eigen::Isometry3d> poses;
  for (int i = 0; i < n; ++i) {
    const double a = -2.6 + 0.8 * i / double(n - 1);
    const Eigen::Vector3d eye(1.0 + 2.2 * std::cos(a), 1.0 + 2.2 * std::sin(a),
                              1.4);
    poses.push_back(models::LookAtOptical(eye, {1.0, 1.0, 0.5}));
  }
  return poses;
}

TEST(BackProject, PlaneAtKnownDistance) {
  // camera 1.5 m above the ground looking straight down
  const models::CameraIntrinsics K = SmallCamera();
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
  X_WO.linear() = Eigen::Vector3d(1, -1, -1).asDiagonal();
  X_WO.translation() = Eigen::Vector3d(0.3, 0.2, 1.5);
  models::DepthImage depth(K.width, K.height);
  for (float& z : depth.depth) z = 1.5f;
  depth.at(3, 4) = 0.0f;  // no return
  depth.at(5, 6) = 0.2f;  // below min_range
  const auto points = BackProject(depth, K, X_WO, 0.5, 4.5);
  EXPECT_EQ(points.size(), size_t(K.width * K.height - 2));
  for (const auto& p : points) EXPECT_NEAR(p.z(), 0.0, 1e-6);
  // pixel (cx, cy) lands right below the camera; row 0 is at the image
  // top, which for this pose is world −y... +y flips: O's +y is W's −y
  const auto first = points.front();  // pixel (0, 0)
  EXPECT_NEAR(first.x(), 0.3 + (0 - K.cx) / K.fx * 1.5, 1e-5);
  EXPECT_NEAR(first.y(), 0.2 - (0 - K.cy) / K.fy * 1.5, 1e-5);
}

// the distance from q to the nearest surface of the scene
double SceneDistance(const Scene& scene, const Eigen::Vector3d& q) {
  return std::min({std::abs(q.z()), std::abs(q.x() - 2.0),
                   std::abs(q.y() - 2.0),
                   std::abs((q - scene.ball).norm() - scene.ball_radius)});
}

TEST(Mapper, FusesFramesOntoTheSurfacesAtTheLeaf) {
  const models::CameraIntrinsics K = SmallCamera();
  const Scene scene;
  MappingOptions o;
  o.fusion = Fusion::kVoxel;
  o.leaf = 0.02;
  Mapper mapper(K, o);
  const auto arc = Arc(5);
  for (size_t i = 0; i < arc.size(); ++i)
    mapper.Add(scene.Render(K, arc[i]), arc[i], i / 30.0);
  const MapResult map = mapper.Finish();
  ASSERT_GT(map.cloud.size(), 1000u);
  EXPECT_EQ(map.summary.frames, 5u);
  EXPECT_LE(map.summary.points_kept, map.summary.points_fused);
  EXPECT_LT(map.summary.points_fused, map.summary.points_back_projected);
  // every fused point is a voxel centroid of surface points: within the
  // leaf's half-diagonal of a surface (exact depth, no noise)
  for (const auto& p : map.cloud.points) {
    ASSERT_LT(SceneDistance(scene, p.cast<double>()),
              0.5 * std::sqrt(3.0) * o.leaf);
  }
  EXPECT_DOUBLE_EQ(map.summary.trajectory.ate_rmse, 0.0);
  EXPECT_EQ(map.summary.timestamps.size(), 5u);
}

// the median and 90th percentile of the cloud's distances to the scene
std::pair<double, double> SceneErrors(const Scene& scene,
                                      const PointCloud& cloud) {
  std::vector<double> d;
  for (const auto& p : cloud.points)
    d.push_back(SceneDistance(scene, p.cast<double>()));
  std::sort(d.begin(), d.end());
  return {d[d.size() / 2], d[size_t(0.9 * double(d.size()))]};
}

// the scene's map from 5 frames of `K` along the arc, depth with Gaussian
// noise of σ = `sigma` (m, seeded)
MapResult MapScene(const models::CameraIntrinsics& K, Fusion fusion,
                   double sigma) {
  const Scene scene;
  MappingOptions o;
  o.fusion = fusion;
  o.leaf = 0.01;
  o.tsdf_truncation = 0.03;
  o.outlier_neighbours = 0;
  Mapper mapper(K, o);
  std::mt19937 rng(7);
  std::normal_distribution<float> noise(0.0f, float(sigma));
  const auto arc = Arc(5);
  for (size_t i = 0; i < arc.size(); ++i) {
    models::DepthImage depth = scene.Render(K, arc[i]);
    for (float& z : depth.depth) {
      if (z > 0 && sigma > 0) z += noise(rng);
    }
    mapper.Add(depth, arc[i], i / 30.0);
  }
  return mapper.Finish();
}

TEST(Mapper, TsdfFusionLiesOnTheSurfacesAndAveragesNoise) {
  // 320 px over 60°: a pixel is 8.7 mm wide at the arc's 2.2 m
  const models::CameraIntrinsics K =
      models::CameraIntrinsics::FromFovy(320, 265, 1.0472);
  const Scene scene;
  const MapResult exact = MapScene(K, Fusion::kTsdf, 0.0);
  ASSERT_GT(exact.cloud.size(), 10000u);
  // exact depth: the zero crossing, interpolated along a voxel edge, lies
  // on a plane; what is left comes from each voxel reading the depth of
  // the nearest pixel (up to half a pixel, 4 mm, along the surface, which
  // on the ground seen at 50-70° from its normal moves the crossing by a
  // few mm) and from the truncated ends at the walls' corner
  const auto [median, p90] = SceneErrors(scene, exact.cloud);
  EXPECT_LT(median, 0.1 * 0.01);
  EXPECT_LT(p90, 0.3 * 0.01);
  // 5 mm of depth noise: the TSDF averages each surface along the rays of
  // every frame; the voxel grid averages only the points that fall in one
  // voxel, and noise scatters points into the voxels in front and behind
  const auto tsdf = SceneErrors(scene, MapScene(K, Fusion::kTsdf, 0.005).cloud);
  const auto voxel =
      SceneErrors(scene, MapScene(K, Fusion::kVoxel, 0.005).cloud);
  // (measured: medians 1.8 and 2.9 mm, p90 5.0 and 6.7 mm)
  EXPECT_LT(tsdf.first, 0.75 * voxel.first);
  EXPECT_LT(tsdf.second, 0.85 * voxel.second);
}

TEST(Mapper, OdometryDriftsDeterministicallyAndIcpCorrectsIt) {
  const models::CameraIntrinsics K = SmallCamera();
  const Scene scene;
  const auto poses = Arc(8);
  std::vector<models::DepthImage> frames;
  for (const auto& X : poses) frames.push_back(scene.Render(K, X));
  const auto run = [&](bool icp, std::uint64_t seed) {
    MappingOptions o;
    o.leaf = 0.01;
    o.poses = PoseSource::kOdometry;
    o.drift.translation_per_metre = 0.05;
    o.drift.rotation_per_metre = 0.02;
    o.seed = seed;
    o.icp = icp;
    o.fusion = Fusion::kVoxel;
    Mapper mapper(K, o);
    for (size_t i = 0; i < poses.size(); ++i)
      mapper.Add(frames[i], poses[i], i / 30.0);
    return mapper.Finish();
  };
  const MapResult drift = run(false, 3), again = run(false, 3);
  const MapResult corrected = run(true, 3);
  const double drift_ate = drift.summary.trajectory.ate_rmse;
  EXPECT_EQ(drift_ate, again.summary.trajectory.ate_rmse);
  EXPECT_EQ(drift.cloud.points, again.cloud.points);
  // 8 steps of ~0.25 m with 5 %/m drift: millimetres of error after the
  // rigid alignment
  EXPECT_GT(drift_ate, 0.002);
  EXPECT_LT(corrected.summary.trajectory.ate_rmse, 0.5 * drift_ate);
  EXPECT_GE(corrected.summary.icp_converged, 6u);
}

// the scene seen by `K` from `poses`, mapped with poses from `source`
// (odometry drifting by 5 cm per metre, or estimated from it)
MapResult MapWithDrift(const models::CameraIntrinsics& K,
                       const std::vector<Eigen::Isometry3d>& poses,
                       const Scene& scene,
                       PoseSource source = PoseSource::kEstimated) {
  MappingOptions o;
  o.leaf = 0.01;
  o.poses = source;
  o.drift.translation_per_metre = 0.05;
  o.drift.rotation_per_metre = 0.02;
  Mapper mapper(K, o);
  for (size_t i = 0; i < poses.size(); ++i) {
    const models::RgbImage rgb = scene.RenderRgb(K, poses[i]);
    mapper.Add(scene.Render(K, poses[i]), poses[i], i / 30.0, &rgb);
  }
  return mapper.Finish();
}

TEST(Mapper, EstimatedPosesRecoverTheTrajectoryTheOdometryLost) {
  const Scene scene;
  const auto arc = Arc(8);
  // 256 px over 60°: 9 mm pixels at the arc's 2.2 m
  const models::CameraIntrinsics K =
      models::CameraIntrinsics::FromFovy(256, 212, 1.0472);
  const MapResult estimated = MapWithDrift(K, arc, scene);
  // the same drift (same seed) without the images
  const double drift_ate = MapWithDrift(K, arc, scene, PoseSource::kOdometry)
                               .summary.trajectory.ate_rmse;
  const MappingSummary& s = estimated.summary;
  EXPECT_TRUE(s.tracking_lost.empty());
  // 7 steps to the previous frame, 6 to the one before
  EXPECT_EQ(s.registrations, 13u);
  // exact depth and texture: the error is the pixels', not the drift's (it
  // halves as the pixels do: measured 2.2, 1.1 and 0.54 mm at 128, 192 and
  // 256 px wide, against the drift's 15.5 mm); the bound allows ~3x
  EXPECT_GT(drift_ate, 0.01);
  EXPECT_LT(s.trajectory.ate_rmse, 0.0015);
  EXPECT_LT(s.trajectory.ate_rmse, 0.1 * drift_ate);
  // fused at the estimated poses: on the surfaces
  const auto [median, p90] = SceneErrors(scene, estimated.cloud);
  EXPECT_LT(median, 0.003);
}

TEST(Mapper, FramesThatDoNotOverlapAreReportedAsTrackingLoss) {
  const Scene scene;
  auto poses = Arc(6);
  // frame 1 looks straight up from 5 m before the walls: every return is
  // beyond max_range, nothing to register it or frame 2 to
  Eigen::Isometry3d up = Eigen::Isometry3d::Identity();
  up.translation() = Eigen::Vector3d(-3, -3, 1.4);
  poses[1] = up;
  const MapResult map = MapWithDrift(SmallCamera(), poses, scene);
  EXPECT_EQ(map.summary.tracking_lost, (std::vector<size_t>{1, 2}));
  EXPECT_EQ(map.summary.frames, 6u);
}

TEST(Mapper, EstimatedPosesRegisterOnTheDepthGivenForRegistration) {
  // the fused depth has no pixel (all left out, as the robot's are); the
  // registration depth has them all: the frames register, the map is empty
  const models::CameraIntrinsics K = SmallCamera();
  const Scene scene;
  MappingOptions o;
  o.poses = PoseSource::kEstimated;
  Mapper mapper(K, o);
  const auto arc = Arc(3);
  const models::DepthImage none(K.width, K.height);
  for (size_t i = 0; i < arc.size(); ++i) {
    const models::RgbImage rgb = scene.RenderRgb(K, arc[i]);
    const models::DepthImage full = scene.Render(K, arc[i]);
    mapper.Add(none, arc[i], i / 30.0, &rgb, &full);
  }
  const MapResult map = mapper.Finish();
  EXPECT_TRUE(map.summary.tracking_lost.empty());
  EXPECT_EQ(map.summary.registrations, 3u);  // 2 steps, 1 to the frame before
  EXPECT_TRUE(map.cloud.empty());
}

TEST(Mapper, EstimatedPosesNeedTheColourImages) {
  const models::CameraIntrinsics K = SmallCamera();
  MappingOptions o;
  o.poses = PoseSource::kEstimated;
  Mapper mapper(K, o);
  const Scene scene;
  const auto arc = Arc(2);
  try {
    mapper.Add(scene.Render(K, arc[0]), arc[0], 0.0);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("need a colour image"),
              std::string::npos)
        << e.what();
  }
  o.icp = true;
  try {
    Mapper refused(K, o);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("poses: estimated"), std::string::npos)
        << e.what();
  }
}

TEST(Mapper, RejectsBadOptionsAndMismatchedFrames) {
  MappingOptions o;
  o.leaf = 0;
  try {
    Mapper m(SmallCamera(), o);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("mapping.leaf = 0"), std::string::npos)
        << e.what();
  }
  Mapper m(SmallCamera(), MappingOptions{});
  EXPECT_THROW(
      m.Add(models::DepthImage(10, 10), Eigen::Isometry3d::Identity(), 0.0),
      std::invalid_argument);
  // no frames: an empty map
  EXPECT_TRUE(m.Finish().cloud.empty());
}

}  // namespace
}  // namespace climb::tem
