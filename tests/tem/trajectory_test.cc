#include "tem/trajectory.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

namespace climb::tem {
namespace {

// a straight line along x from 0 to 2 m, 21 frames at 10 Hz (2 s)
struct Line {
  std::vector<double> t;
  std::vector<Eigen::Isometry3d> poses;
  Line() {
    for (int i = 0; i <= 20; ++i) {
      t.push_back(0.1 * i);
      Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
      X.translation() = Eigen::Vector3d(0.1 * i, 0, 1);
      poses.push_back(X);
    }
  }
};

TEST(CompareTrajectories, ARigidlyMovedEstimateHasNoAlignedError) {
  const Line truth;
  // the whole estimate moved and turned: what a SLAM system with another
  // world origin reports
  Eigen::Isometry3d S = Eigen::Isometry3d::Identity();
  S.linear() = Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()).matrix();
  S.translation() = Eigen::Vector3d(0.3, -0.2, 0.1);
  std::vector<Eigen::Isometry3d> est;
  for (const auto& X : truth.poses) est.push_back(S * X);
  const TrajectoryErrors e = CompareTrajectories(truth.t, est, truth.poses);
  // Horn's alignment undoes S up to rounding
  EXPECT_LT(e.ate_rmse, 1e-9);
  EXPECT_LT(e.ate_max, 1e-9);
  EXPECT_TRUE((e.alignment * S).isApprox(Eigen::Isometry3d::Identity(), 1e-9));
  // relative motions are untouched by a rigid move
  ASSERT_TRUE(e.rpe_per_second && e.rpe_per_metre);
  EXPECT_LT(*e.rpe_per_second, 1e-9);
  EXPECT_LT(*e.rpe_per_metre, 1e-9);
}

TEST(CompareTrajectories, LinearDriftGivesItsRateAsRelativeError) {
  const Line truth;
  // each frame drifts 1 cm sideways per metre travelled
  std::vector<Eigen::Isometry3d> est = truth.poses;
  for (auto& X : est) X.translation().y() += 0.01 * X.translation().x();
  const TrajectoryErrors e = CompareTrajectories(truth.t, est, truth.poses);
  // 1 s = 10 frames = 1 m: every pair 1 s or 1 m apart drifted 1 cm (the
  // true and estimated motions differ by (0, 0.01, 0))
  ASSERT_TRUE(e.rpe_per_second && e.rpe_per_metre);
  EXPECT_EQ(e.rpe_second_pairs, 11u);
  EXPECT_EQ(e.rpe_metre_pairs, 11u);
  EXPECT_NEAR(*e.rpe_per_second, 0.01, 1e-9);
  EXPECT_NEAR(*e.rpe_per_metre, 0.01, 1e-9);
  // the drifted line is the true one turned by atan(0.01) and stretched by
  // √(1 + 10⁻⁴): after the rotation only the stretch is left, at most
  // 1 m · 5·10⁻⁵ at the ends
  EXPECT_LT(e.ate_max, 6e-5);
  // unaligned, the end would be 2 cm off
  EXPECT_GT(
      (est.back().translation() - truth.poses.back().translation()).norm(),
      0.019);
}

TEST(CompareTrajectories, ShortTrajectoriesHaveNoRelativeErrorAndSayWhy) {
  const Line line;
  const std::vector<double> t(line.t.begin(), line.t.begin() + 5);
  const std::vector<Eigen::Isometry3d> p(line.poses.begin(),
                                         line.poses.begin() + 5);
  const TrajectoryErrors e = CompareTrajectories(t, p, p);
  EXPECT_FALSE(e.rpe_per_second);
  EXPECT_FALSE(e.rpe_per_metre);
  EXPECT_EQ(e.rpe_per_second_missing,
            "the trajectory lasts 0.400 s, less than 1 s");
  EXPECT_EQ(e.rpe_per_metre_missing,
            "the true path is 0.400 m long, less than 1 m");
  EXPECT_THROW(CompareTrajectories({}, {}, {}), std::invalid_argument);
  EXPECT_THROW(CompareTrajectories(t, p, {p[0]}), std::invalid_argument);
}

}  // namespace
}  // namespace climb::tem
