#include "planner/planner.h"

#include <gtest/gtest.h>

#include <chrono>

#include "planner/kinematics.h"
#include "sanitized.h"
#include "scenarios/climb.h"
#include "scenarios/scenario.h"

namespace climb::planner {
namespace {

using models::JointVector;

scenarios::Scenario Shipped(const std::string& name) {
  return scenarios::LoadScenario(std::string(CLIMB_SOURCE_DIR) + "/scenarios/" +
                                 name + ".yaml");
}

PlannerOptions TestOptions() {
  PlannerOptions o;
  o.time_limit = 60;  // generous on a loaded 2-core machine
  // ASan + UBSan run the search ~5-10x slower
  if (kSanitized) o.time_limit *= 8;
  return o;
}

PlanResult Plan(const scenarios::Scenario& sc,
                const PlannerOptions& o = TestOptions()) {
  return PlanClimb(sc.truss, sc.start, sc.goal.point, sc.goal.tolerance, {}, o);
}

// How much finer than the planner's resolution CheckPlan re-checks a path:
// ten times in the Release build. The sanitizer build re-checks three times
// finer: it is there for memory errors, which the same code paths show at
// any spacing, and at ten its re-checks took minutes of the CI's time.
constexpr int kRecheckDivisor = kSanitized ? 3 : 10;

// Where both grippers are and what they hold as a plan's steps go on.
struct Holding {
  std::array<Eigen::Isometry3d, 2> X_WG;  // X_WG1, X_WG2
  std::array<std::string, 2> held;        // "" when open
  JointVector q{JointVector::Zero()};
};

// The robot straight on the scenario's start grasp.
Holding StartOf(const scenarios::Scenario& sc) {
  const models::ClimbotParams params;
  Holding h;
  h.X_WG[0] = sim::PlacementPose(sc.truss, sc.start, params);
  h.X_WG[1] =
      h.X_WG[0] * models::ForwardKinematics(params, JointVector::Zero());
  h.held[sc.start.gripper - 1] = sc.start.member;
  return h;
}

void CheckSteps(const models::Truss& truss, const PlanResult& r, Holding* h,
                bool recheck_paths = true);

// Every grasp lies on its member's axis within the extent, clear of the
// linkers, on a member the gripper can hold; every step starts where the
// last ended and ends on its target grasp; every joint path is
// collision-free when re-checked kRecheckDivisor times finer than the
// planner's resolution against the same truss.
void CheckPlan(const scenarios::Scenario& sc, const PlanResult& r) {
  ASSERT_EQ(r.grasps.size(), r.steps.size() + 1);
  EXPECT_EQ(r.grasps.front().member, sc.start.member);
  EXPECT_EQ(r.grasps.front().gripper, sc.start.gripper);
  Holding h = StartOf(sc);
  CheckSteps(sc.truss, r, &h);
}

// CheckPlan's checks of the grasps after the first and of the steps, from
// where the robot holds at *h (updated to where the steps leave it); the
// paths' collision re-checks, the slow part, only if `recheck_paths`
void CheckSteps(const models::Truss& truss, const PlanResult& r, Holding* h,
                bool recheck_paths) {
  const models::ClimbotParams params;
  const PlannerOptions o = TestOptions();
  ASSERT_EQ(r.grasps.size(), r.steps.size() + 1);
  for (size_t i = 1; i < r.grasps.size(); ++i) {
    const Grasp& g = r.grasps[i];
    const auto m = truss.FindMember(g.member);
    ASSERT_TRUE(m.has_value()) << g.member;
    const models::Member& member = truss.members[*m];
    EXPECT_GE(g.s, 0.0);
    EXPECT_LE(g.s, member.Length());
    std::string why;
    EXPECT_TRUE(GraspPositionAllowed(truss, *m, g.s, params, o.grasps, &why))
        << g.member << " at " << g.s << ": " << why;
    const Eigen::Vector3d p = member.PointAt(g.s);
    for (const models::Linker& l : truss.linkers)
      EXPECT_GE((p - l.position).norm() - l.BoundingRadius(),
                o.grasps.linker_clearance - 1e-9);
    EXPECT_GE(2 * member.radius, params.min_pole_diameter - 1e-12);
    EXPECT_LE(2 * member.radius, params.max_pole_diameter + 1e-12);
  }

  // replay the poses of both grippers through the steps
  std::array<Eigen::Isometry3d, 2>& X_WG = h->X_WG;
  std::array<std::string, 2>& held = h->held;
  // the re-check asks MuJoCo alone, not the planner's primitive model
  MotionOptions exact = o.motion;
  exact.primitive_collisions = false;
  MotionPlanner checker(truss, params, exact);
  JointVector& q_prev = h->q;
  for (size_t k = 0; k < r.steps.size(); ++k) {
    const PlanStep& step = r.steps[k];
    const int base = 3 - step.swing;
    ASSERT_GE(step.q.size(), 2u);
    ASSERT_EQ(step.t.size(), step.q.size());
    // continuity: a step starts at the previous step's end (1e-12: copied)
    EXPECT_LT((step.q.front() - q_prev).cwiseAbs().maxCoeff(), 1e-12)
        << "step " << k;
    EXPECT_EQ(step.base.member, held[base - 1]);
    StepRequest req;
    req.base = base;
    req.X_WB = X_WG[base - 1];
    req.base_member = held[base - 1];
    req.from_member = held[step.swing - 1];
    req.target_member = step.target.member;
    req.q_start = step.q.front();
    req.q_goal = step.q.back();
    for (size_t i = 1; i < step.q.size(); ++i) {
      EXPECT_GT(step.t[i], step.t[i - 1]);
      if (!recheck_paths) continue;
      const JointVector& a = step.q[i - 1];
      const JointVector& b = step.q[i];
      const int n = std::max(
          1, static_cast<int>(std::ceil(
                 (b - a).norm() / (checker.Resolution() / kRecheckDivisor))));
      for (int j = 0; j <= n; ++j) {
        const JointVector q = a + (static_cast<double>(j) / n) * (b - a);
        std::string why;
        ASSERT_TRUE(checker.Valid(req, q, &why))
            << "step " << k << " segment " << i << " at " << j << "/" << n
            << ": " << why;
      }
    }
    // the swing gripper ends on its target grasp: its centre on the axis at
    // s and its approach axis at the grasp angle (1e-6: the IK residual)
    const Eigen::Isometry3d X_WS =
        SwingPose(params, base, req.X_WB, step.q.back());
    const models::Member& target = truss.MemberById(step.target.member);
    const Eigen::Isometry3d X_WT =
        models::GraspFrame(target, step.target.s, step.target.angle);
    EXPECT_LT((X_WS.translation() - X_WT.translation()).norm(), 1e-6)
        << "step " << k;
    EXPECT_LT((X_WS.linear().col(2) - X_WT.linear().col(2)).norm(), 1e-6)
        << "step " << k;
    // the jaws' x axis lies along the member, either way round
    EXPECT_LT(
        std::abs(std::abs(X_WS.linear().col(0).dot(target.Direction())) - 1),
        1e-6)
        << "step " << k;
    // the gripper now holds its grasp: the planner takes the grasp frame
    // (jaws either way round) as the next step's base, not the forward
    // kinematics, so that IK residuals do not add up over the steps
    X_WG[step.swing - 1] =
        X_WS.linear().col(0).dot(X_WT.linear().col(0)) > 0
            ? X_WT
            : X_WT * Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ());
    held[step.swing - 1] = step.target.member;
    q_prev = step.q.back();
  }
}

TEST(PlanClimb, Exp1TrueTruss) {
  const auto sc = Shipped("exp1");
  const PlanResult r = Plan(sc);
  ASSERT_TRUE(r.found) << r.reason;
  CheckPlan(sc, r);
  EXPECT_LE(
      (sc.truss.MemberById(r.grasps.back().member).PointAt(r.grasps.back().s) -
       sc.goal.point)
          .norm(),
      sc.goal.tolerance);
  EXPECT_GT(r.statistics.ompl_calls, 0);
  EXPECT_EQ(static_cast<int>(r.statistics.ompl_seconds.size()),
            r.statistics.ompl_calls);
}

// The HeldStart of a robot at *h, its pose given by gripper `base`.
HeldStart HeldAt(const Holding& h, int base) {
  HeldStart start;
  start.base = base;
  start.X_WB = h.X_WG[base - 1];
  start.q = h.q;
  start.members = h.held;
  return start;
}

// After the first step of exp1's plan both grippers hold; the climb planned
// afresh from there is a plan as CheckPlan defines one from that state, and
// it reaches the goal. From where the whole plan ends, the plan is no step.
TEST(PlanClimbFrom, PlansTheRestFromWhereBothGrippersHold) {
  const auto sc = Shipped("exp1");
  const PlanResult whole = Plan(sc);
  ASSERT_TRUE(whole.found) << whole.reason;
  ASSERT_GE(whole.steps.size(), 2u);
  PlanResult first = whole;
  first.steps.resize(1);
  first.grasps.resize(2);
  Holding h = StartOf(sc);
  CheckSteps(sc.truss, first, &h);
  const Holding after_first = h;

  // either gripper's pose as the start's base: the other follows from q
  // (the first only under the sanitizers: the same code, 30x slower)
  for (const int base :
       kSanitized ? std::vector<int>{1} : std::vector<int>{1, 2}) {
    const PlanResult rest =
        PlanClimbFrom(sc.truss, HeldAt(after_first, base), sc.goal.point,
                      sc.goal.tolerance, {}, TestOptions());
    ASSERT_TRUE(rest.found) << "base " << base << ": " << rest.reason;
    ASSERT_FALSE(rest.steps.empty());
    const int first_base = 3 - rest.steps.front().swing;
    EXPECT_EQ(rest.grasps.front().gripper, first_base);
    EXPECT_EQ(rest.grasps.front().member, after_first.held[first_base - 1]);
    // the paths re-checked for one of the two, in Release: they take
    // seconds, and ASan finds nothing in them the other tests' do not run
    Holding replay = after_first;
    CheckSteps(sc.truss, rest, &replay, base == 1 && !kSanitized);
    const Grasp& last = rest.grasps.back();
    EXPECT_LE((sc.truss.MemberById(last.member).PointAt(last.s) - sc.goal.point)
                  .norm(),
              sc.goal.tolerance);
  }

  // at the goal already: a plan of no steps, its one grasp the start's
  Holding end = StartOf(sc);
  CheckSteps(sc.truss, whole, &end, false);
  const PlanResult none = PlanClimbFrom(sc.truss, HeldAt(end, 1), sc.goal.point,
                                        sc.goal.tolerance, {}, TestOptions());
  ASSERT_TRUE(none.found) << none.reason;
  EXPECT_TRUE(none.steps.empty());
  ASSERT_EQ(none.grasps.size(), 1u);
  EXPECT_EQ(none.grasps.front().member, end.held[0]);
}

// A held start that does not fit the truss is refused, naming what is wrong.
TEST(PlanClimbFrom, AHeldStartThatDoesNotFitIsRefused) {
  const auto sc = Shipped("exp1");
  Holding h = StartOf(sc);
  h.held[2 - sc.start.gripper] = sc.start.member;  // both on the start member
  const auto refusal = [&](const HeldStart& start) {
    try {
      PlanClimbFrom(sc.truss, start, sc.goal.point, sc.goal.tolerance);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  HeldStart unknown = HeldAt(h, sc.start.gripper);
  unknown.members[0] = "m99";
  EXPECT_NE(refusal(unknown).find("'m99', which the truss does not have"),
            std::string::npos)
      << refusal(unknown);
  // the straight robot's far gripper is ~1 m from the start member's axis
  EXPECT_NE(refusal(HeldAt(h, sc.start.gripper)).find("mm from the axis of"),
            std::string::npos)
      << refusal(HeldAt(h, sc.start.gripper));
  HeldStart nan = HeldAt(h, sc.start.gripper);
  nan.q[2] = std::nan("");
  EXPECT_NE(refusal(nan).find("not finite"), std::string::npos);
  HeldStart bad_base = HeldAt(h, sc.start.gripper);
  bad_base.base = 3;
  EXPECT_NE(refusal(bad_base).find("start.base"), std::string::npos)
      << refusal(bad_base);
}

TEST(PlanClimb, ShippedScenariosWithReachableGoals) {
  // under the sanitizers the ladder only (the quickest): the others run the
  // same search 25-46x slower (4.8 of the sanitizer tree's 15 minutes),
  // for memory errors the ladder's plan shows as well
  const std::vector<const char*> names =
      kSanitized ? std::vector<const char*>{"ladder"}
                 : std::vector<const char*>{"ladder", "random", "exp2",
                                            "scaffold_bay"};
  for (const char* name : names) {
    const auto sc = Shipped(name);
    const PlanResult r = Plan(sc);
    ASSERT_TRUE(r.found) << name << ": " << r.reason;
    CheckPlan(sc, r);
  }
}

TEST(PlanClimb, AStepWhoseFirstCallRunsOutIsDeferredNotDropped) {
  // first OMPL calls of 50 checks are too small for most of exp1's steps
  // (they spend 800-7000): the steps are deferred, then planned with the
  // full budget, and the plan is still found. Release only: the paths it
  // runs are those of Exp1TrueTruss, and under the sanitizers it took 3.5
  // minutes of the CI
  if (kSanitized) GTEST_SKIP() << "Release only (see the comment)";
  const auto sc = Shipped("exp1");
  PlannerOptions o = TestOptions();
  o.first_call_checks = 50;
  const PlanResult r = Plan(sc, o);
  ASSERT_TRUE(r.found) << r.reason;
  CheckPlan(sc, r);
  EXPECT_GE(r.statistics.edges_deferred, 3);
  EXPECT_GT(r.statistics.ompl_calls,
            static_cast<int>(r.steps.size()) + r.statistics.edges_failed);
}

TEST(PlanClimb, SameSeedSamePlan) {
  const auto sc = Shipped("ladder");
  PlannerOptions o = TestOptions();
  o.seed = 5;
  const PlanResult a = Plan(sc, o);
  const PlanResult b = Plan(sc, o);
  ASSERT_TRUE(a.found) << a.reason;
  ASSERT_EQ(a.steps.size(), b.steps.size());
  for (size_t k = 0; k < a.steps.size(); ++k) {
    ASSERT_EQ(a.steps[k].q.size(), b.steps[k].q.size());
    for (size_t i = 0; i < a.steps[k].q.size(); ++i)
      EXPECT_EQ(a.steps[k].q[i], b.steps[k].q[i]);  // bit-identical
    EXPECT_EQ(a.steps[k].target.member, b.steps[k].target.member);
    EXPECT_EQ(a.steps[k].target.s, b.steps[k].target.s);
  }
}

TEST(PlanClimb, GoalFarFromEveryMemberIsNoPlanWithAReason) {
  const auto sc = Shipped("exp1");
  const PlanResult r = PlanClimb(sc.truss, sc.start, {5, 5, 5}, 0.15);
  EXPECT_FALSE(r.found);
  EXPECT_NE(r.reason.find("goal unreachable from any member"),
            std::string::npos)
      << r.reason;
  EXPECT_TRUE(r.steps.empty());
}

TEST(PlanClimb, GoalOnAMemberOutOfReachIsNoPlanWithAReason) {
  // a second truss 3 m away: graspable, but no chain of grasps leads there
  auto sc = Shipped("exp1");
  sc.truss.members.push_back({"far", {4, 0, 0.5}, {4, 0, 1.5}, 0.03});
  const PlanResult r = PlanClimb(sc.truss, sc.start, {4, 0, 1.0}, 0.15);
  EXPECT_FALSE(r.found);
  EXPECT_NE(r.reason.find("no chain of graspable positions"), std::string::npos)
      << r.reason;
}

TEST(PlanClimb, TimeLimitEndsTheSearchWithAReason) {
  const auto sc = Shipped("exp1");
  PlannerOptions o;
  // a tenth of what exp1's plan takes in Release (~0.15 s)
  o.time_limit = 0.015;
  o.motion.planning_time = 0.5;
  const auto t0 = std::chrono::steady_clock::now();
  const PlanResult r = Plan(sc, o);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
          .count();
  EXPECT_FALSE(r.found);
  EXPECT_NE(r.reason.find("time limit of 0.015 s"), std::string::npos)
      << r.reason;
  EXPECT_TRUE(r.statistics.time_limit_reached);
  // a climb whose search the clock ended is a failure of its own kind
  scenarios::ClimbOptions climb_options;
  climb_options.planner = o;
  const scenarios::ClimbResult climb =
      scenarios::Climb(sc.truss, sc.truss, sc.start, sc.goal.point,
                       sc.goal.tolerance, {}, climb_options);
  EXPECT_EQ(climb.failure_kind, "time limit") << climb.reason;
  // the limit is checked between expansions and before each OMPL call
  // (each at most planning_time = 0.5 s): 0.015 + 0.5 s plus slack for a
  // loaded machine
  EXPECT_LT(seconds, 2.0);
}

TEST(PlanClimb, CheckBudgetEndsTheSearchTheSameWayEveryTime) {
  // exp1's plan needs ~20 OMPL calls of up to 12000 checks each: a budget
  // of 3000 is spent in the first ones, whatever the machine's load
  const auto sc = Shipped("exp1");
  PlannerOptions o = TestOptions();
  o.max_validity_checks = 3000;
  const PlanResult a = Plan(sc, o);
  const PlanResult b = Plan(sc, o);
  EXPECT_FALSE(a.found);
  EXPECT_NE(a.reason.find("budget of 3000 validity checks"), std::string::npos)
      << a.reason;
  EXPECT_EQ(a.reason, b.reason);
  EXPECT_EQ(a.statistics.ompl_calls, b.statistics.ompl_calls);
  EXPECT_EQ(a.statistics.validity_checks, b.statistics.validity_checks);
  EXPECT_FALSE(a.statistics.time_limit_reached);
}

TEST(PlanClimb, OmplCallsTheClockCutAreCounted) {
  // 1 µs is less than any of exp1's OMPL calls needs (a straight joint
  // path alone takes tens of checks of ~9 µs): every call that does not
  // succeed at once is cut by the clock, not by its check budget
  const auto sc = Shipped("exp1");
  PlannerOptions o = TestOptions();
  o.motion.planning_time = 1e-6;
  o.max_expansions = 50;
  const PlanResult r = Plan(sc, o);
  EXPECT_GT(r.statistics.wall_clock_stops, 0) << r.reason;
  EXPECT_LE(r.statistics.wall_clock_stops, r.statistics.ompl_calls);
  // with the default 12000-check budget per call and a generous clock,
  // every call ends on its own
  o = TestOptions();
  o.max_validity_checks = 30000;
  const PlanResult own = Plan(sc, o);
  EXPECT_EQ(own.statistics.wall_clock_stops, 0) << own.reason;
}

TEST(PlanClimb, BadOptionsNameTheField) {
  const auto sc = Shipped("exp1");
  PlannerOptions o;
  o.motion.planner = "magic";
  try {
    Plan(sc, o);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("planner.motion.planner = 'magic'"),
              std::string::npos)
        << e.what();
  }
  o = PlannerOptions();
  o.motion.range = -1;
  try {
    Plan(sc, o);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("range"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace climb::planner
