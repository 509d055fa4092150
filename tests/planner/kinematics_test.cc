#include "planner/kinematics.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <random>

#include "sim/scene.h"
#include "sim/world.h"

namespace climb::planner {
namespace {

using models::ClimbotParams;
using models::JointVector;

// a random joint vector within the limits, T joints kept 0.05 rad off
// their limits and away from the elbow singularity (|t2| > 0.05) so that
// the recovered branch is well defined
JointVector RandomQ(std::mt19937& rng, const ClimbotParams& p) {
  JointVector q;
  for (int j = 0; j < 5; ++j) {
    const double lo = p.limits[j].limited ? p.limits[j].lower + 0.05 : -M_PI;
    const double hi = p.limits[j].limited ? p.limits[j].upper - 0.05 : M_PI;
    q[j] = std::uniform_real_distribution<double>(lo, hi)(rng);
  }
  if (std::abs(q[2]) < 0.05) q[2] = std::copysign(0.05, q[2] + 1e-12);
  return q;
}

double AngleDistance(const JointVector& a, const JointVector& b) {
  double d = 0;
  for (int j = 0; j < 5; ++j) d = std::max(d, std::abs(WrapAngle(a[j] - b[j])));
  return d;
}

double PoseError(const Eigen::Isometry3d& A, const Eigen::Isometry3d& B) {
  return std::max(
      (A.translation() - B.translation()).norm(),
      Eigen::AngleAxisd(A.linear().transpose() * B.linear()).angle());
}

TEST(InverseKinematics, StraightPoseRoundTrip) {
  const ClimbotParams p;
  const auto sols =
      InverseKinematics(p, models::ForwardKinematics(p, JointVector::Zero()));
  ASSERT_FALSE(sols.empty());
  bool found = false;
  for (const auto& s : sols)
    found |= AngleDistance(s.q, JointVector::Zero()) < 1e-6;
  EXPECT_TRUE(found);
}

TEST(InverseKinematics, RoundTripsOverRandomPosesForEveryBranch) {
  const ClimbotParams p;
  std::mt19937 rng(42);
  std::array<int, 4> recovered{};  // trials whose own q came back, by branch
  std::array<int, 4> returned{};   // solutions returned, by branch
  constexpr int kTrials = 2000;
  for (int trial = 0; trial < kTrials; ++trial) {
    const JointVector q = RandomQ(rng, p);
    const Eigen::Isometry3d X_G1G2 = models::ForwardKinematics(p, q);
    const auto sols = InverseKinematics(p, X_G1G2);
    ASSERT_FALSE(sols.empty()) << "trial " << trial << " q " << q.transpose();
    bool own = false;
    for (const auto& s : sols) {
      // every branch reproduces the pose: the IK keeps only solutions within
      // its 1e-6 residual, far above double rounding (~1e-15 per matrix
      // product over a ~1 m chain)
      EXPECT_LT(PoseError(models::ForwardKinematics(p, s.q), X_G1G2), 1e-6)
          << "branch " << s.branch;
      for (int j = 1; j <= 3; ++j) {
        EXPECT_GE(s.q[j], p.limits[j].lower);
        EXPECT_LE(s.q[j], p.limits[j].upper);
      }
      ++returned[s.branch];
      // q is recovered to 1e-6 rad: away from the singularities (|t2| ≥
      // 0.05) acos and atan2 lose at most ~1e-12 rad
      if (AngleDistance(s.q, q) < 1e-6) {
        own = true;
        ++recovered[s.branch];
      }
    }
    EXPECT_TRUE(own) << "trial " << trial << " q " << q.transpose();
  }
  for (int b = 0; b < 4; ++b) {
    EXPECT_GT(recovered[b], kTrials / 20) << "branch " << b;
    EXPECT_GT(returned[b], kTrials / 20) << "branch " << b;
  }
}

TEST(InverseKinematics, UnreachablePosesHaveNoSolution) {
  const ClimbotParams p;
  Eigen::Isometry3d X_G1G2_far =
      models::ForwardKinematics(p, JointVector::Zero());
  X_G1G2_far.translation() *= 1.01;  // beyond the straight chain
  EXPECT_TRUE(InverseKinematics(p, X_G1G2_far).empty());
  // a twist about the chain's straight axis that no joint provides: turn
  // G2 about its own x (along the pole) by 0.3 rad
  JointVector q;
  q << 0.3, 0.5, 0.8, -0.4, 0.2;
  const Eigen::Isometry3d X_G1G2_twisted =
      models::ForwardKinematics(p, q) *
      Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX());
  EXPECT_TRUE(InverseKinematics(p, X_G1G2_twisted).empty());
}

TEST(InverseKinematics, RejectsAnotherChainStructure) {
  ClimbotParams p;
  p.dh[2].alpha = 0.1;
  try {
    InverseKinematics(p, Eigen::Isometry3d::Identity());
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("DH row 2"), std::string::npos)
        << e.what();
  }
}

// MuJoCo's forward kinematics of the generated MJCF agrees with the DH
// chain, and SetRootPose puts G1 where a G2-held configuration needs it
TEST(ForwardKinematics, MatchesMujocoOfTheGeneratedMjcf) {
  const ClimbotParams p;
  models::Truss truss;
  truss.members.push_back({"m0", {0, 0, 0.2}, {0, 0, 2.2}, 0.025});
  models::RobotPlacement start{"m0", 1.0, 0.0, 1};
  sim::World world(sim::BuildScene(truss, start));
  std::mt19937 rng(7);
  for (int trial = 0; trial < 200; ++trial) {
    const JointVector q = RandomQ(rng, p);
    world.SetJointPositions(q);
    world.Forward();
    const Eigen::Isometry3d X_G1G2 =
        world.GraspPose(1).inverse() * world.GraspPose(2);
    // the MJCF carries 9 significant digits per pose: rounding of ~1e-9 per
    // body over 7 bodies stays far below 1e-6
    EXPECT_LT(PoseError(X_G1G2, models::ForwardKinematics(p, q)), 1e-6)
        << "q " << q.transpose();

    // held by G2 at a given pose: the root goes to X_WG2 · X_G1G2⁻¹
    const Eigen::Isometry3d X_WG2 =
        models::GraspFrame(truss.members[0], 0.3 + trial * 0.005, 0.1 * trial);
    world.SetRootPose(SwingPose(p, 2, X_WG2, q));
    world.UpdateCollisions();
    EXPECT_LT(PoseError(world.GraspPose(2), X_WG2), 1e-6);
  }
}

TEST(GraspInverseKinematics, SolutionsHoldTheMemberOnItsAxis) {
  const ClimbotParams p;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  int solved = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const int base = trial % 2 == 0 ? 1 : 2;
    // a base pose, and a member through a point the chain reaches
    const JointVector q0 = RandomQ(rng, p);
    const Eigen::Isometry3d X_WB(Eigen::AngleAxisd(
        u(rng) * M_PI, Eigen::Vector3d(u(rng), u(rng), 1).normalized()));
    const Eigen::Vector3d p_WS = SwingPose(p, base, X_WB, q0).translation();
    const Eigen::Vector3d axis =
        Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized();
    const models::Member m{"m", p_WS - 0.7 * axis, p_WS + 0.8 * axis, 0.03};
    for (const auto& sol : GraspInverseKinematics(p, base, X_WB, m, 0.7)) {
      ++solved;
      const Eigen::Isometry3d X_WS = SwingPose(p, base, X_WB, sol.q);
      EXPECT_LT(PoseError(X_WS, sol.X_WS), 1e-6);
      EXPECT_LT(PoseError(X_WS, GripperPose(m, 0.7, sol.angle, sol.flipped)),
                1e-6);
      EXPECT_LT((X_WS.translation() - p_WS).norm(), 1e-6);
    }
  }
  // most random members through a reachable point are graspable
  EXPECT_GT(solved, 300);
}

}  // namespace
}  // namespace climb::planner
