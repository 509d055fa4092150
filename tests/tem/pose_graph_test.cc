#include <gtest/gtest.h>

#include <cmath>
#include <vector>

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

}  // namespace
}  // namespace climb::tem::internal
