#include "collision_model.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <random>

#include "planner/motion.h"
#include "planner/planner.h"
#include "sanitized.h"
#include "scenarios/scenario.h"

namespace climb::planner {
namespace {

using Eigen::Vector3d;
using models::JointVector;
using Shape = PrimitiveModel::Shape;

Shape Capsule(const Vector3d& a, const Vector3d& b, double r) {
  Shape s;
  s.p0 = a;
  s.p1 = b;
  s.r = r;
  return s;
}

Shape Box(const Vector3d& c, const Eigen::Matrix3d& R, const Vector3d& h) {
  Shape s;
  s.box = true;
  s.p0 = c;
  s.R = R;
  s.h = h;
  return s;
}

Eigen::Matrix3d Rz(double t) {
  return Eigen::AngleAxisd(t, Vector3d::UnitZ()).toRotationMatrix();
}

// gaps of known geometry. Within kFreeGap, and for overlaps, Gap is the
// distance (1e-9 m: rounding); farther apart it may be any lower bound above
// kFreeGap (a box's centre distance less its half diagonal).
TEST(PrimitiveGap, KnownGeometry) {
  constexpr double kNear = 5e-5;  // under kFreeGap: the exact distance
  // parallel capsules 0.1 m apart, radii 0.02 and 0.03
  EXPECT_NEAR(PrimitiveModel::Gap(Capsule({0, 0, 0}, {1, 0, 0}, 0.02),
                                  Capsule({0.5, 0.1, 0}, {2, 0.1, 0}, 0.03)),
              0.05, 1e-9);
  // crossing at right angles 0.2 m apart in z
  EXPECT_NEAR(PrimitiveModel::Gap(Capsule({-1, 0, 0}, {1, 0, 0}, 0.01),
                                  Capsule({0, -1, 0.2}, {0, 1, 0.2}, 0.01)),
              0.18, 1e-9);
  // end to end: the nearest points are the ends
  EXPECT_NEAR(PrimitiveModel::Gap(Capsule({0, 0, 0}, {1, 0, 0}, 0.01),
                                  Capsule({1.3, 0.4, 0}, {2, 2, 0}, 0.01)),
              0.5 - 0.02, 1e-9);
  // a sphere off a box turned 30° about z, along the box's x axis
  const Eigen::Matrix3d R = Rz(M_PI / 6);
  const Vector3d c(1, 2, 3);
  const Shape box = Box(c, R, {0.1, 0.05, 0.02});
  const Vector3d p = c + R * Vector3d(0.14 + kNear, 0, 0);
  EXPECT_NEAR(PrimitiveModel::Gap(box, Capsule(p, p, 0.04)), kNear, 1e-9);
  const Vector3d far = c + R * Vector3d(0.3, 0, 0);
  const double bound = PrimitiveModel::Gap(box, Capsule(far, far, 0.04));
  EXPECT_GT(bound, PrimitiveModel::kFreeGap);
  EXPECT_LE(bound, 0.16 + 1e-12);
  // a segment along the box's z beside its edge, diagonally off it by
  // (6.03, 8.04) mm: 10.05 mm
  const Vector3d q = c + R * Vector3d(0.10603, 0.05804, 0);
  EXPECT_NEAR(
      PrimitiveModel::Gap(
          Capsule(q - Vector3d(0, 0, 1), q + Vector3d(0, 0, 1), 0.01), box),
      kNear, 1e-9);
  // a slanted segment that enters the box through its top face
  EXPECT_NEAR(
      PrimitiveModel::Gap(Capsule(c + R * Vector3d(-0.5, 0.02, 0.2),
                                  c + R * Vector3d(0.5, -0.02, -0.154), 0.02),
                          box),
      -0.02, 1e-9);
  // a segment through the box: overlapping by its whole radius
  EXPECT_NEAR(PrimitiveModel::Gap(Capsule({0, 2, 3}, {2, 2, 3}, 0.03), box),
              -0.03, 1e-9);
  // unit cubes, the second turned 45°: its corner reaches √2/2
  const Shape cube =
      Box({0, 0, 0}, Eigen::Matrix3d::Identity(), Vector3d::Constant(0.5));
  EXPECT_NEAR(
      PrimitiveModel::Gap(cube, Box({0.5 + std::sqrt(0.5) + kNear, 0, 0},
                                    Rz(M_PI / 4), Vector3d::Constant(0.5))),
      kNear, 1e-9);
  // overlapping by 0.2 m along x
  EXPECT_NEAR(PrimitiveModel::Gap(
                  cube, Box({0.8, 0.1, 0}, Rz(0), Vector3d::Constant(0.5))),
              -0.2, 1e-9);
}

scenarios::Scenario Shipped(const std::string& name) {
  return scenarios::LoadScenario(std::string(CLIMB_SOURCE_DIR) + "/scenarios/" +
                                 name + ".yaml");
}

// A random step request on `truss`: a random gripper holds a random member
// at a random place and angle; the swing gripper leaves and targets random
// members, from configurations that put it near them at times.
StepRequest RandomRequest(const models::Truss& truss, std::mt19937* rng) {
  auto uniform = [&](double lo, double hi) {
    return std::uniform_real_distribution<double>(lo, hi)(*rng);
  };
  auto member = [&]() -> const models::Member& {
    return truss.members[std::uniform_int_distribution<size_t>(
        0, truss.members.size() - 1)(*rng)];
  };
  StepRequest r;
  r.base = uniform(0, 1) < 0.5 ? 1 : 2;
  const models::Member& base = member();
  r.base_member = base.id;
  r.X_WB =
      models::GraspFrame(base, uniform(0, base.Length()), uniform(-M_PI, M_PI));
  r.target_member = member().id;
  r.from_member = uniform(0, 1) < 0.5 ? member().id : "";
  return r;
}

JointVector RandomJoints(std::mt19937* rng) {
  const models::ClimbotParams p;
  JointVector q;
  for (int j = 0; j < 5; ++j)
    q[j] = std::uniform_real_distribution<double>(p.limits[j].lower,
                                                  p.limits[j].upper)(*rng);
  return q;
}

// The property the planner relies on: with the primitive model in front,
// every validity verdict is MuJoCo's, on random configurations of trusses
// with box and sphere linkers, near the ground and far from it. Printed: how
// often the model answered alone, and how often it was unsure where MuJoCo
// then found the configuration free (where it would have been stricter).
TEST(PrimitiveModel, EveryVerdictIsMuJoCos) {
  const int per_scenario = kSanitized ? 4000 : 20000;
  const models::ClimbotParams params;
  MotionOptions on, off;
  off.primitive_collisions = false;
  for (const char* name :
       {"exp1", "ladder", "scaffold_bay", "tower", "random"}) {
    const scenarios::Scenario sc = Shipped(name);
    MotionPlanner fast(sc.truss, params, on);
    MotionPlanner exact(sc.truss, params, off);
    std::mt19937 rng(11);
    int valid = 0, stricter = 0;
    StepRequest r;
    for (int i = 0; i < per_scenario; ++i) {
      // a new request every 20 configurations; its q_goal and q_start near
      // some of them, so that the swing gripper's contact zones count
      if (i % 20 == 0) r = RandomRequest(sc.truss, &rng);
      const JointVector q = RandomJoints(&rng);
      if (i % 20 == 1) r.q_goal = q;
      if (i % 20 == 2) r.q_start = q;
      const auto before = fast.check_counts();
      const bool v = fast.Valid(r, q);
      std::string why;
      ASSERT_EQ(v, exact.Valid(r, q, &why))
          << name << " configuration " << i << ": the primitive model said "
          << (v ? "free" : "contact") << " at q = " << q.transpose()
          << "; MuJoCo: " << why;
      valid += v;
      stricter += v && fast.check_counts().mujoco > before.mujoco;
    }
    const MotionPlanner::CheckCounts c = fast.check_counts();
    EXPECT_EQ(c.primitive_free + c.primitive_contact + c.mujoco, per_scenario);
    // the comparison means something only with both verdicts common
    EXPECT_GE(valid, per_scenario / 20) << name;
    EXPECT_LE(valid, per_scenario - per_scenario / 20) << name;
    // and the model is worth having: it answers most checks alone
    EXPECT_GE(c.primitive_free + c.primitive_contact, per_scenario / 2) << name;
    std::printf(
        "%s: %d configurations, %d valid; the primitive model answered %lld "
        "free and %lld in contact, MuJoCo %lld, of which %d free (stricter "
        "alone)\n",
        name, per_scenario, valid, c.primitive_free, c.primitive_contact,
        c.mujoco, stricter);
  }
}

// With the primitive model in front, a plan is the very plan MuJoCo alone
// gives: the same steps and waypoints, bit for bit, after the same checks.
TEST(PrimitiveModel, ThePlanIsMuJoCosPlan) {
  const scenarios::Scenario sc = Shipped("exp1");
  PlannerOptions o;
  o.time_limit = kSanitized ? 480 : 60;
  PlannerOptions exact = o;
  exact.motion.primitive_collisions = false;
  const PlanResult a =
      PlanClimb(sc.truss, sc.start, sc.goal.point, sc.goal.tolerance, {}, o);
  const PlanResult b = PlanClimb(sc.truss, sc.start, sc.goal.point,
                                 sc.goal.tolerance, {}, exact);
  ASSERT_TRUE(a.found) << a.reason;
  ASSERT_EQ(a.steps.size(), b.steps.size());
  for (size_t k = 0; k < a.steps.size(); ++k) {
    ASSERT_EQ(a.steps[k].q.size(), b.steps[k].q.size()) << "step " << k;
    for (size_t i = 0; i < a.steps[k].q.size(); ++i)
      EXPECT_EQ(a.steps[k].q[i], b.steps[k].q[i]) << k << " " << i;
  }
  EXPECT_EQ(a.statistics.validity_checks, b.statistics.validity_checks);
}

}  // namespace
}  // namespace climb::planner
