#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "models/camera.h"
#include "rgbd_odometry.h"

namespace climb::tem::internal {
namespace {

using Matrix6d = Eigen::Matrix<double, 6, 6>;

// 12 camera poses on a circle of radius 1 m, each looking at its centre
std::vector<Eigen::Isometry3d> Ring() {
  std::vector<Eigen::Isometry3d> poses;
  for (int i = 0; i < 12; ++i) {
    const double a = 2 * M_PI * i / 12;
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() = Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).matrix();
    X.translation() = Eigen::Vector3d(std::cos(a), std::sin(a), 1.0);
    poses.push_back(X);
  }
  return poses;
}

// RMS of the camera centres' errors (node 0 is held at the truth, so no
// alignment is needed)
double PositionRms(const std::vector<Eigen::Isometry3d>& a,
                   const std::vector<Eigen::Isometry3d>& b) {
  double sum = 0;
  for (size_t i = 0; i < a.size(); ++i)
    sum += (a[i].translation() - b[i].translation()).squaredNorm();
  return std::sqrt(sum / double(a.size()));
}

// the relative motion T of an edge from `source` to `target`
Eigen::Isometry3d Relative(const std::vector<Eigen::Isometry3d>& poses,
                           size_t source, size_t target) {
  return poses[target].inverse() * poses[source];
}

TEST(PoseGraph, LoopClosureRemovesTheDriftAndAFalseLoopIsPruned) {
  const auto truth = Ring();
  // odometry with a bias: every step turns 2 mrad too far and slips 2 mm
  // sideways, so the drift grows along the ring (to ~3 cm at its end,
  // within the 5 cm the line process accepts: a loop closure off by more
  // is taken for a false one)
  Eigen::Isometry3d bias = Eigen::Isometry3d::Identity();
  bias.linear() = Eigen::AngleAxisd(0.002, Eigen::Vector3d::UnitZ()).matrix();
  bias.translation() = Eigen::Vector3d(0, 0.002, 0);
  // the information of a registration with ~10^4 correspondences
  const Matrix6d information = 1e4 * Matrix6d::Identity();
  std::vector<PoseGraphEdge> edges;
  std::vector<Eigen::Isometry3d> chained{truth[0]};
  for (size_t i = 1; i < truth.size(); ++i) {
    const Eigen::Isometry3d T = Relative(truth, i, i - 1) * bias;
    edges.push_back({i, i - 1, T, information, false});
    chained.push_back(chained.back() * T);
  }
  const double drift = PositionRms(chained, truth);
  ASSERT_GT(drift, 0.01);

  // without a loop the chain is all the graph knows: nothing moves
  const PoseGraphResult open = OptimisePoseGraph(chained, edges, 0.05);
  EXPECT_NEAR(PositionRms(open.poses, truth), drift, 1e-6);

  // the loop closure (exact) and a false one (1 m off), both uncertain
  edges.push_back({11, 0, Relative(truth, 11, 0), information, true});
  Eigen::Isometry3d wrong = Relative(truth, 6, 0);
  wrong.translation() += Eigen::Vector3d(1.0, 0, 0);
  edges.push_back({6, 0, wrong, information, true});
  const PoseGraphResult closed = OptimisePoseGraph(chained, edges, 0.05);
  EXPECT_EQ(closed.uncertain_kept, 1u);
  EXPECT_LT((closed.poses[0].translation() - truth[0].translation()).norm(),
            1e-12);
  const auto gap = [&](const std::vector<Eigen::Isometry3d>& poses) {
    return (Relative(poses, 11, 0).translation() -
            Relative(truth, 11, 0).translation())
        .norm();
  };
  // the loop closes: the last frame meets the first as it truly does (the
  // chain misses it by 22 mm; measured 0.05 mm after)
  EXPECT_GT(gap(chained), 0.02);
  EXPECT_LT(gap(closed.poses), 0.001);
  // and the bias is spread over the ring's 12 steps: what is left is the
  // bias bending the whole ring, not its accumulation (measured 13 -> 5 mm)
  EXPECT_LT(PositionRms(closed.poses, truth), 0.5 * drift);
}

// A truss-like scene as surface points: the ground z = 0 over 3 m × 3 m
// (2 cm apart, the refinement's leaf) and four members of radius 25 mm (two
// upright, one along x, one along y; 5 mm apart), with the outward normal of
// each point.
struct SurfacePoint {
  Eigen::Vector3d p, n;
};
std::vector<SurfacePoint> TrussSurface() {
  std::vector<SurfacePoint> s;
  for (int i = 0; i <= 150; ++i)
    for (int j = 0; j <= 150; ++j)
      s.push_back(
          {{-1.5 + 0.02 * i, -1.5 + 0.02 * j, 0}, Eigen::Vector3d::UnitZ()});
  const auto member = [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    const Eigen::Vector3d axis = (b - a).normalized();
    const Eigen::Vector3d u = axis.unitOrthogonal(), v = axis.cross(u);
    for (double t = 0; t <= (b - a).norm(); t += 0.005) {
      for (int k = 0; k < 32; ++k) {
        const double phi = 2 * M_PI * k / 32;
        const Eigen::Vector3d n = std::cos(phi) * u + std::sin(phi) * v;
        s.push_back({a + t * axis + 0.025 * n, n});
      }
    }
  };
  member({-0.5, -0.4, 0}, {-0.5, -0.4, 1.5});
  member({0.6, 0.3, 0}, {0.6, 0.3, 1.2});
  member({-0.5, -0.4, 1.0}, {0.8, -0.4, 1.0});
  member({0.6, -0.9, 0.6}, {0.6, 0.9, 0.6});
  return s;
}

// What a camera at X_WO sees of the surface: the points facing it within
// 4 m, in its optical frame, with Gaussian noise of σ along the ray (as a
// depth camera errs). Occlusion is left out: the refinement does not need it.
std::vector<Eigen::Vector3f> Frame(const std::vector<SurfacePoint>& surface,
                                   const Eigen::Isometry3d& X_WO, double sigma,
                                   std::mt19937& rng) {
  std::normal_distribution<double> noise(0.0, sigma);
  std::vector<Eigen::Vector3f> frame;
  const Eigen::Isometry3d X_OW = X_WO.inverse();
  for (const SurfacePoint& q : surface) {
    const Eigen::Vector3d p_O = X_OW * q.p;
    if (p_O.z() < 0.5 || p_O.norm() > 4.0) continue;
    if (q.n.dot(X_WO.translation() - q.p) <= 0) continue;
    frame.push_back((p_O + noise(rng) * p_O.normalized()).cast<float>());
  }
  return frame;
}

TEST(ModelRefinement, RemovesABiasTheRegistrationsAccumulated) {
  // 12 views on a 100° arc of radius 2.5 m, 1.3 m up, looking at the members
  std::vector<Eigen::Isometry3d> truth;
  for (int i = 0; i < 12; ++i) {
    const double a = -2.4 + 1.75 * i / 11.0;
    truth.push_back(models::LookAtOptical(
        {2.5 * std::cos(a), 2.5 * std::sin(a), 1.3}, {0, 0, 0.6}));
  }
  // the bias of exp2's RGB-D odometry (measured: the estimate turns
  // ~0.15° too far about the vertical and slips ~12 mm sideways over the
  // scan): every step turns 0.3 mrad about the camera's y and slips 1 mm
  // along its x, chained from the first (true) pose
  Eigen::Isometry3d bias = Eigen::Isometry3d::Identity();
  bias.linear() = Eigen::AngleAxisd(3e-4, Eigen::Vector3d::UnitY()).matrix();
  bias.translation() = Eigen::Vector3d(0.001, 0, 0);
  std::vector<Eigen::Isometry3d> drifted{truth[0]};
  for (size_t i = 1; i < truth.size(); ++i)
    drifted.push_back(drifted.back() * Relative(truth, i, i - 1) * bias);
  const double drift = PositionRms(drifted, truth);
  ASSERT_GT(drift, 0.005);

  const std::vector<SurfacePoint> surface = TrussSurface();
  std::mt19937 rng(3);
  std::vector<std::vector<Eigen::Vector3f>> frames;
  // 3 mm: the Kinect v2's axial σ at 3 m
  for (const Eigen::Isometry3d& X : truth)
    frames.push_back(Frame(surface, X, 0.003, rng));
  const ModelRefinementResult refined =
      RefineAgainstModel(frames, drifted, ModelRefinementOptions());
  EXPECT_EQ(refined.refused, 0u);
  // the first frame keeps its place
  EXPECT_LT((refined.poses[0].translation() - truth[0].translation()).norm(),
            1e-9);
  // the drift is 7.1 mm RMS; two rounds leave 2.9 mm (measured: 4.3, 2.9,
  // 2.1 and 2.1 mm after one to four rounds, each round moving every frame
  // part of the way to the others); the bound allows ~30% more
  EXPECT_LT(PositionRms(refined.poses, truth), 0.55 * drift);

  // a frame without points (every pixel out of range) is refused and stays
  std::vector<std::vector<Eigen::Vector3f>> holed = frames;
  holed[5].clear();
  ModelRefinementOptions once;
  once.rounds = 1;
  const ModelRefinementResult kept = RefineAgainstModel(holed, drifted, once);
  EXPECT_EQ(kept.refused, 1u);
  // moved only as the first frame's correction moves every frame
  EXPECT_LT((kept.poses[5].translation() - drifted[5].translation()).norm(),
            0.005);

  // no rounds: the poses as given
  ModelRefinementOptions none;
  none.rounds = 0;
  EXPECT_NEAR(
      PositionRms(RefineAgainstModel(frames, drifted, none).poses, truth),
      drift, 1e-12);
}

}  // namespace
}  // namespace climb::tem::internal
