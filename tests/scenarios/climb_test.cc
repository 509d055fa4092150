// Plan on a model, execute on the true truss (scenarios/climb.h) and the
// capture rule of sim/execution.h.

#include "scenarios/climb.h"

#include <gtest/gtest.h>

#include <cmath>

#include "planner/kinematics.h"
#include "planner/motion.h"
#include "scenarios/scenario.h"
#include "sim/world.h"

namespace climb::scenarios {
namespace {

const std::string kDir = CLIMB_SOURCE_DIR "/scenarios/";

models::Truss OneMember(double radius = 0.025) {
  models::Truss t;
  t.members.push_back({"m0", {0, 0, 1}, {2, 0, 1}, radius});
  return t;
}

TEST(CheckCapture, AcceptsWithinToleranceAndNamesTheOffsetOtherwise) {
  const models::Truss truss = OneMember();
  const models::ClimbotParams params;
  const sim::CaptureTolerance tol;  // 10 mm, 5°
  Eigen::Isometry3d X = models::GraspFrame(truss.members[0], 0.7, 0.3);
  sim::CaptureCheck c = sim::CheckCapture(truss, X, params, tol);
  EXPECT_TRUE(c.captured) << c.why;
  EXPECT_NEAR(c.radial, 0, 1e-12);
  EXPECT_NEAR(c.s, 0.7, 1e-12);
  // 23 mm off across the axis: the message gives the offset in mm
  X.translation() += Eigen::Vector3d(0, 0.023, 0);
  c = sim::CheckCapture(truss, X, params, tol);
  EXPECT_FALSE(c.captured);
  EXPECT_NEAR(c.radial, 0.023, 1e-12);
  EXPECT_NE(c.why.find("23 mm radial offset"), std::string::npos) << c.why;
  // 8 mm off passes, but jaws turned 7° about the approach axis do not
  X = models::GraspFrame(truss.members[0], 0.7, 0.0);
  X.translation() += Eigen::Vector3d(0, 0.008, 0);
  EXPECT_TRUE(sim::CheckCapture(truss, X, params, tol).captured);
  X.linear() =
      X.linear() * Eigen::AngleAxisd(7 * M_PI / 180, Eigen::Vector3d::UnitZ())
                       .toRotationMatrix();
  c = sim::CheckCapture(truss, X, params, tol);
  EXPECT_FALSE(c.captured);
  EXPECT_NEAR(c.angle, 7 * M_PI / 180, 1e-9);
  EXPECT_NE(c.why.find("7.0°"), std::string::npos) << c.why;
  // a 90 mm pole is outside the 40–80 mm gripper range
  const models::Truss thick = OneMember(0.045);
  c = sim::CheckCapture(thick, models::GraspFrame(thick.members[0], 1, 0),
                        params, tol);
  EXPECT_FALSE(c.captured);
  EXPECT_NE(c.why.find("diameter 90 mm"), std::string::npos) << c.why;
  // beyond the end b
  X = models::GraspFrame(truss.members[0], 2.0, 0);
  X.translation().x() += 0.03;
  c = sim::CheckCapture(truss, X, params, tol);
  EXPECT_FALSE(c.captured);
  EXPECT_NE(c.why.find("30 mm beyond end b"), std::string::npos) << c.why;
}

TEST(ClipLinkersAtStart, ShrinksALinkerTheStartBodyOccupies) {
  const models::Truss truth = OneMember();
  models::RobotPlacement start;  // angle 0: the robot stands up (+z)
  start.member = "m0";
  start.s = 1.0;
  models::Truss model = truth;
  // a sphere beside the robot's body (radius 45-50 mm), its surface 30 mm
  // from the body's axis: 15-20 mm into the body
  models::Linker over;
  over.id = "n0";
  over.shape = models::LinkerShape::kSphere;
  over.position = {1.0, 0.15, 1.2};
  over.size.x() = 0.12;
  models::Linker away = over;  // at the member's end, clear of the robot
  away.id = "n1";
  away.position = {0, 0, 1};
  away.size.x() = 0.05;
  model.linkers = {over, away};
  const models::ClimbotParams params;
  const std::vector<std::string> clipped =
      ClipLinkersAtStart(truth, start, params, &model);
  EXPECT_EQ(clipped, std::vector<std::string>{"n0"});
  ASSERT_EQ(model.linkers.size(), 2u);
  // shrunk by that depth and the 2 mm clearance (MuJoCo's depth of the
  // deepest geom, a round at a time)
  EXPECT_LT(model.linkers[0].size.x(), 0.12 - 0.02);
  EXPECT_GT(model.linkers[0].size.x(), 0.12 - 0.05);
  EXPECT_EQ(model.linkers[1].size.x(), 0.05);
  // the robot at its start touches no linker of the clipped model
  sim::SceneOptions options;
  options.validate_truss = false;
  sim::World world(sim::BuildScene(model, start, options));
  world.UpdateCollisions();
  for (const sim::RobotContact& c : world.RobotTrussContacts())
    EXPECT_TRUE(c.is_member) << c.robot_geom << " ~ " << c.truss_object;
  // a linker about a point of the robot's body cannot be: it is removed
  model.linkers = {over};
  model.linkers[0].position = {1.0, 0, 1.25};
  EXPECT_EQ(ClipLinkersAtStart(truth, start, params, &model).size(), 1u);
  EXPECT_TRUE(model.linkers.empty());
}

TEST(MatchStart, ProjectsOntoTheNearestModelledAxisAndOrientsIt) {
  const models::Truss truth = OneMember();
  models::RobotPlacement start{"m0", 0.8, 0.4, 1};
  // the model: the member found 4 mm lower, its ends reversed and shortened
  models::Truss model;
  model.members.push_back({"t7", {1.9, 0, 0.996}, {0.1, 0, 0.996}, 0.024});
  model.members.push_back({"t8", {0, 1, 1}, {2, 1, 1}, 0.024});
  const StartMatch m = MatchStart(truth, start, model);
  ASSERT_TRUE(m.found) << m.reason;
  EXPECT_EQ(m.placement.member, "t7");
  EXPECT_NEAR(m.offset, 0.004, 1e-9);
  // a ↔ b swapped, so s counts from x = 0.1 like the truth's from x = 0
  const models::Member& t7 =
      *m.model.FindMember("t7") == 0 ? m.model.members[0] : m.model.members[1];
  EXPECT_NEAR(t7.a.x(), 0.1, 1e-12);
  EXPECT_NEAR(m.placement.s, 0.7, 1e-9);
  // the approach axis is the true one's, to the angle the 4 mm drop makes
  // seen from the true grasp centre (z tilts by atan(0.004 / r) at most; the
  // frames' z axes are compared directly)
  const Eigen::Isometry3d X_true =
      models::GraspFrame(truth.members[0], start.s, start.angle);
  const Eigen::Isometry3d X_model =
      models::GraspFrame(t7, m.placement.s, m.placement.angle);
  EXPECT_GT(X_true.linear().col(2).dot(X_model.linear().col(2)),
            std::cos(1e-6));
  EXPECT_GT(X_true.linear().col(0).dot(X_model.linear().col(0)),
            std::cos(1e-6));
  // nothing within 50 mm: no match, and the reason says how far the nearest is
  model.members[0].a.z() = model.members[0].b.z() = 1.08;
  const StartMatch far = MatchStart(truth, start, model);
  EXPECT_FALSE(far.found);
  EXPECT_NE(far.reason.find("80 mm"), std::string::npos) << far.reason;
}

// the scenario's truss with every member but the start one moved `d` across
// its axis (toward +z, projected off the axis)
models::Truss ShiftedOffTheStart(const Scenario& sc, double d) {
  models::Truss model = sc.truss;
  for (models::Member& m : model.members) {
    if (m.id == sc.start.member) continue;
    const Eigen::Vector3d shift =
        d * models::ReferencePerpendicular(m.Direction());
    m.a += shift;
    m.b += shift;
  }
  return model;
}

class Exp1Climb : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { planner::SeedOmpl(1); }
  Exp1Climb() {
    // only the planner's check budgets end its OMPL calls, so that the
    // plans are the same in every build: under the sanitizers a call is ~10x
    // slower and the 0.5 s wall limit cut it first (a shifted model then
    // got no plan)
    options_.planner.motion.planning_time = 30;
  }
  Scenario sc_ = LoadScenario(kDir + "exp1.yaml");
  ClimbOptions options_;
};

TEST_F(Exp1Climb, ClimbsToTheGoalOnTheTrueTruss) {
  const ClimbResult r = Climb(sc_.truss, sc_.truss, sc_.start, sc_.goal.point,
                              sc_.goal.tolerance, {}, options_);
  ASSERT_TRUE(r.plan.found) << r.plan.reason;
  ASSERT_TRUE(r.execution.has_value());
  EXPECT_EQ(r.outcome, "success") << r.reason;
  EXPECT_EQ(r.execution->steps.size(), r.plan.steps.size());
  // with the true truss the only error is the servos' and the welds': with
  // gravity compensated every grasp closes within a few mm of the axis
  // (the capture tolerance is 10 mm)
  EXPECT_LT(r.execution->max_radial_offset, 0.005);
  EXPECT_LE(r.execution->goal_distance, sc_.goal.tolerance);
  // every grasp landed on the member the plan meant (same ids as the truth)
  for (size_t k = 0; k < r.plan.steps.size(); ++k)
    EXPECT_EQ(r.execution->steps[k].member, r.plan.steps[k].target.member);
}

TEST_F(Exp1Climb, MembersShiftedAcrossTheirAxesMissTheFirstTransfer) {
  // every member but the start one moved 30 mm across its axis (toward +z,
  // projected off the axis): inchworm steps on the start member still land,
  // the first transfer reaches for a member that is not there
  const models::Truss model = ShiftedOffTheStart(sc_, 0.03);
  const ClimbResult r = Climb(sc_.truss, model, sc_.start, sc_.goal.point,
                              sc_.goal.tolerance, {}, options_);
  ASSERT_TRUE(r.plan.found) << r.plan.reason;
  int first_transfer = -1;
  for (size_t k = 0; k < r.plan.steps.size() && first_transfer < 0; ++k) {
    if (r.plan.steps[k].target.member != sc_.start.member)
      first_transfer = static_cast<int>(k) + 1;
  }
  ASSERT_GT(first_transfer, 0);
  EXPECT_EQ(r.outcome, "failure");
  EXPECT_EQ(r.failure_kind, "missed grasp") << r.reason;
  EXPECT_EQ(r.failed_step, first_transfer) << r.reason;
  EXPECT_NE(
      r.reason.find("missed grasp at step " + std::to_string(first_transfer)),
      std::string::npos)
      << r.reason;
}

TEST_F(Exp1Climb, ReplanningFromTheMeasuredJointsCorrectsAMisplacedStart) {
  // a plan made for a start 30 mm further along the start member than the
  // robot really holds: open loop, every step is carried 30 mm off and the
  // gripper hits a member or misses it (the capture tolerance is 10 mm;
  // here the first transfer's fingers run into its pole); closed loop, each
  // step is re-planned from the measured joints and the believed base, so
  // with a believed start that is right the climb lands where planned
  models::RobotPlacement planned_start = sc_.start;
  planned_start.s += 0.03;
  const planner::PlanResult plan =
      planner::PlanClimb(sc_.truss, planned_start, sc_.goal.point,
                         sc_.goal.tolerance, {}, options_.planner);
  ASSERT_TRUE(plan.found) << plan.reason;
  auto execute = [&](const sim::ExecutionOptions& execution) {
    sim::SceneOptions scene;
    sim::World world(sim::BuildScene(sc_.truss, sc_.start, scene), "test");
    return sim::ExecuteClimb(world, sc_.truss, ExecutionSteps(plan),
                             sc_.goal.point, sc_.goal.tolerance, {}, execution);
  };
  const sim::ExecutionResult open = execute({});
  EXPECT_FALSE(open.success);
  EXPECT_TRUE(open.failure_kind == "missed grasp" ||
              open.failure_kind == "collision")
      << open.reason;

  StepReplanner replanner(sc_.truss, sc_.start, plan, {}, options_.planner);
  sim::ExecutionOptions closed;
  closed.before_step = [&](size_t k, const sim::World& w,
                           std::vector<sim::ExecutionStep>* steps) {
    return replanner(k, w, steps);
  };
  const sim::ExecutionResult r = execute(closed);
  EXPECT_TRUE(r.success) << r.reason;
  ASSERT_EQ(r.steps.size(), plan.steps.size());
  for (size_t k = 0; k < r.steps.size(); ++k) {
    EXPECT_EQ(r.steps[k].replan.rfind("re-planned", 0), 0u)
        << k << ": " << r.steps[k].replan;
    EXPECT_EQ(r.steps[k].member, plan.steps[k].target.member);
  }
  // as on the true truss with a true plan: within a few mm of the axis
  EXPECT_LT(r.max_radial_offset, 0.005);
}

TEST_F(Exp1Climb, TheRobotPausesAtEachApproachesStart) {
  // the hook is called once per step, with the robot at rest where the
  // final approach starts (the servos lag ~0.01 rad), and the rest of the
  // step it is handed starts there at t = 0
  const planner::PlanResult plan =
      planner::PlanClimb(sc_.truss, sc_.start, sc_.goal.point,
                         sc_.goal.tolerance, {}, options_.planner);
  ASSERT_TRUE(plan.found) << plan.reason;
  sim::World world(sim::BuildScene(sc_.truss, sc_.start, {}), "test");
  std::vector<size_t> calls;
  sim::ExecutionOptions options;
  options.before_approach = [&](size_t k, sim::World& w,
                                sim::ExecutionStep* rest) {
    calls.push_back(k);
    EXPECT_EQ(rest->trajectory.t.front(), 0.0);
    EXPECT_LT(
        (w.JointPositions() - rest->trajectory.q.front()).cwiseAbs().maxCoeff(),
        0.02)
        << "step " << k + 1;
    const planner::PlanStep& p = plan.steps[k];
    EXPECT_EQ(rest->trajectory.q.back(), p.q.back());
    // the swing gripper is approach_distance from its grasp
    const Eigen::Isometry3d X_WG = models::GraspFrame(
        sc_.truss.MemberById(p.target.member), p.target.s, p.target.angle);
    EXPECT_NEAR(
        (w.GraspPose(p.swing).translation() - X_WG.translation()).norm(),
        planner::MotionOptions{}.approach_distance, 0.01);
    return "paused";
  };
  const sim::ExecutionResult r =
      sim::ExecuteClimb(world, sc_.truss, ExecutionSteps(plan), sc_.goal.point,
                        sc_.goal.tolerance, {}, options);
  EXPECT_TRUE(r.success) << r.reason;
  ASSERT_EQ(calls.size(), plan.steps.size());
  for (size_t k = 0; k < calls.size(); ++k) {
    EXPECT_EQ(calls[k], k);
    EXPECT_EQ(r.steps[k].look, "paused");
  }
}

TEST_F(Exp1Climb, LookingBeforeAGraspCorrectsAMemberModelled30mmOff) {
  // every member but the start one modelled 30 mm off across its axis: blind,
  // the first transfer misses (MembersShiftedAcrossTheirAxesMissTheFirst-
  // Transfer). Looking with the hand camera at each approach's start refits
  // the target (no scan points here: the look's alone), and the first
  // transfer lands, and each grasp that closed tells the model that its
  // member runs through the jaws. (The climb's outcome is not asserted:
  // later steps rest on planning the rest afresh, tested apart.)
  const models::Truss model = ShiftedOffTheStart(sc_, 0.03);
  options_.look.emplace().seed = 3;
  const ClimbResult r = Climb(sc_.truss, model, sc_.start, sc_.goal.point,
                              sc_.goal.tolerance, {}, options_);
  ASSERT_TRUE(r.plan.found) << r.plan.reason;
  ASSERT_TRUE(r.execution.has_value());
  size_t first_transfer = r.plan.steps.size();
  for (size_t k = 0; k < r.plan.steps.size(); ++k) {
    if (r.plan.steps[k].target.member != sc_.start.member) {
      first_transfer = k;
      break;
    }
  }
  ASSERT_LT(first_transfer, r.execution->steps.size()) << r.reason;
  ASSERT_GT(r.looks.size(), first_transfer);
  for (size_t k = 0; k <= first_transfer; ++k) {
    const LookRecord& l = r.looks[k];
    EXPECT_EQ(l.step, static_cast<int>(k) + 1);
    EXPECT_GT(l.points, 1000u) << "step " << l.step;
    EXPECT_TRUE(l.refitted) << "step " << l.step << ": " << l.why;
    // the stereo camera's σ at 15 cm is ~0.4 mm: the refit axis lands
    // within 3 mm of the truth (the figure) wherever it looked
    EXPECT_LT(l.offset_after, 0.003) << "step " << l.step;
    // the grasp after the look closed on the member the plan meant
    EXPECT_EQ(r.execution->steps[k].member, r.plan.steps[k].target.member)
        << "step " << l.step << ": " << r.reason;
  }
  EXPECT_NEAR(r.looks[first_transfer].offset_before, 0.03, 0.001);
  // the refit member already ran through the closed jaws: the look left it
  // within 3 mm of the truth, and the robot's belief of its jaws is good to
  // a fraction of a millimetre; it stays the planned member
  ASSERT_GT(r.welds.size(), first_transfer);
  for (size_t k = 0; k <= first_transfer; ++k) {
    const WeldRecord& w = r.welds[k];
    EXPECT_EQ(w.step, static_cast<int>(k) + 1);
    EXPECT_EQ(w.member, r.plan.steps[k].target.member) << "step " << w.step;
    EXPECT_LT(w.offset_before, 0.003) << "step " << w.step;
  }
  // the first transfer's look moved its grasp 30 mm, beyond the 10 mm
  // capture tolerance: the rest was planned afresh before the next step
  ASSERT_FALSE(r.rest_plans.empty());
  const RestPlanRecord& rest = r.rest_plans.front();
  EXPECT_EQ(rest.step, static_cast<int>(first_transfer) + 2);
  EXPECT_EQ(rest.why.rfind("a look moved the grasp on " +
                               r.plan.steps[first_transfer].target.member,
                           0),
            0u)
      << rest.why;
}

// Two level poles 0.4 m apart, one above the other, the robot on the lower
// (p0), straight out level rather than toward p1; the goal in the middle of
// p1, one step away.
struct TwoPoles {
  models::Truss truth;
  models::RobotPlacement start;
  Eigen::Vector3d goal{0, 0, 1.6};
  TwoPoles() {
    truth.members.push_back({"p0", {-0.6, 0, 1.2}, {0.6, 0, 1.2}, 0.025});
    truth.members.push_back({"p1", {-0.6, 0, 1.6}, {0.6, 0, 1.6}, 0.025});
    start.member = "p0";
    start.s = 0.6;
    start.angle = M_PI / 2;
    start.gripper = 1;
  }
};

TEST(StepReplanner, AStepThatNoLongerFitsStopsWhenItCannotReplan) {
  // the one step planned onto the true p1; the model the robot re-plans on
  // has p1 moved off the plan's grasp, and a pole p2 across the way the
  // robot would swing, which OMPL, with a single check, cannot go around:
  // re-planning fails. 4 mm off, within the 10 mm capture tolerance, the
  // planned motion still runs; 30 mm off it would miss, and with the
  // joints 0.2 rad from its start (beyond the 0.1 rad tracking limit) the
  // servos would jump: then the step stops with the reason
  planner::SeedOmpl(1);
  const TwoPoles t;
  const planner::PlanResult plan =
      planner::PlanClimb(t.truth, t.start, t.goal, 0.15);
  ASSERT_TRUE(plan.found) << plan.reason;
  ASSERT_EQ(plan.steps.size(), 1u);
  sim::World world(sim::BuildScene(t.truth, t.start, {}), "test");
  planner::PlannerOptions budget;
  budget.motion.max_checks = 1;
  struct Case {
    double off, jump;
    std::string stop;
  };
  for (const Case& c :
       {Case{0.004, 0, ""},
        Case{0.03, 0, "ends 30.0 mm from p1's modelled axis"},
        Case{0.004, 0.2, "starts 0.20 rad from the measured joints"}}) {
    models::Truss model = t.truth;
    model.members[1].a.y() += c.off;
    model.members[1].b.y() += c.off;
    model.members.push_back({"p2", {0, -1.2, 1.4}, {0, -0.1, 1.4}, 0.02});
    models::JointVector q = plan.steps[0].q.front();
    q[2] += c.jump;
    world.SetJointPositions(q);
    StepReplanner replanner(model, t.start, plan, {}, budget);
    std::vector<sim::ExecutionStep> steps = ExecutionSteps(plan);
    const std::string said = replanner(0, world, &steps);
    const sim::ExecutionStep& step = steps[0];
    EXPECT_EQ(said.rfind("kept: ", 0), 0u) << said << " / " << step.stop;
    if (c.stop.empty()) {
      EXPECT_TRUE(step.stop.empty()) << step.stop;
    } else {
      EXPECT_NE(step.stop.find(c.stop), std::string::npos) << step.stop;
    }
  }
}

// Three level poles 0.55 m apart, one above the other (one step between
// neighbours, none past one), the robot on the lowest as in TwoPoles; the
// goal in the middle of the highest, two steps away.
struct ThreePoles {
  models::Truss truth;
  models::RobotPlacement start = TwoPoles().start;
  Eigen::Vector3d goal{0, 0, 2.3};
  ThreePoles() {
    for (int i = 0; i < 3; ++i) {
      const double z = 1.2 + 0.55 * i;
      truth.members.push_back(
          {"p" + std::to_string(i), {-0.6, 0, z}, {0.6, 0, z}, 0.025});
    }
  }
};

// The plan is made on ThreePoles; the climb runs on a truth with p2 moved
// 0.12 m sideways, and the robot re-plans on that truth (as if a look had
// found where p2 is). The step onto p2 then ends 120 mm from its axis and
// cannot run; only a plan of the rest made afresh from where both grippers
// hold reaches the goal.
TEST(StepReplanner, AStepThatCannotRunIsReplacedByARestPlannedAfresh) {
  planner::SeedOmpl(1);
  const ThreePoles poles;
  const models::Truss& planned_on = poles.truth;
  models::Truss truth = planned_on;
  truth.members[2].a.y() += 0.12;
  truth.members[2].b.y() += 0.12;
  const models::RobotPlacement& start = poles.start;
  const planner::PlanResult plan =
      planner::PlanClimb(planned_on, start, poles.goal, 0.15);
  ASSERT_TRUE(plan.found) << plan.reason;
  size_t onto_p2 = 0;  // the first step onto p2
  while (onto_p2 < plan.steps.size() &&
         plan.steps[onto_p2].target.member != "p2")
    ++onto_p2;
  ASSERT_GT(onto_p2, 0u) << "p2 must lie beyond one step";
  ASSERT_LT(onto_p2, plan.steps.size());
  // the goal moved with p2, for the goal check on the truth
  const Eigen::Vector3d true_goal(0, 0.12, 2.3);

  for (const bool plan_rest : {false, true}) {
    sim::World world(sim::BuildScene(truth, start, {}), "test");
    StepReplanner replanner(truth, start, plan, {}, {});
    if (plan_rest) replanner.PlanRestTo(true_goal, 0.15);
    sim::ExecutionOptions options;
    options.before_step = [&](size_t k, const sim::World& w,
                              std::vector<sim::ExecutionStep>* steps) {
      return replanner(k, w, steps);
    };
    const sim::ExecutionResult r = sim::ExecuteClimb(
        world, truth, ExecutionSteps(plan), true_goal, 0.15, {}, options);
    if (!plan_rest) {
      EXPECT_EQ(r.failure_kind, "no motion") << r.reason;
      EXPECT_EQ(r.failed_step, static_cast<int>(onto_p2) + 1);
      EXPECT_NE(r.reason.find("mm from p2's modelled axis"), std::string::npos)
          << r.reason;
      EXPECT_TRUE(replanner.rest_plans().empty());
      continue;
    }
    EXPECT_TRUE(r.success) << r.reason;
    ASSERT_EQ(replanner.rest_plans().size(), 1u);
    const RestPlanRecord& rest = replanner.rest_plans()[0];
    EXPECT_EQ(rest.step, static_cast<int>(onto_p2) + 1);
    EXPECT_EQ(rest.why,
              "step " + std::to_string(onto_p2 + 1) + " could not run");
    EXPECT_TRUE(rest.found) << rest.reason;
    ASSERT_FALSE(r.steps.empty());
    EXPECT_EQ(r.steps.back().member, "p2");
    // the steps run are those before it and the new plan's
    EXPECT_EQ(r.steps.size(), onto_p2 + static_cast<size_t>(rest.steps));
    EXPECT_NE(r.steps[onto_p2].replan.find("planned the rest afresh"),
              std::string::npos)
        << r.steps[onto_p2].replan;
    // as the jaws centre it, the last grasp lies on the true p2's axis
    EXPECT_LT(r.steps.back().radial_offset, 0.005);
  }
}

// Five level poles 0.55 m apart, the robot on the lowest, the goal on the
// highest, p4, which its model lacks: from the start the hand camera cannot
// see p4 (the free gripper reaches 1.27 m up, the camera 0.5 m beyond, to
// z 3.1; p4 is at 3.4), from p3 and p2 it can.
TEST(LookFurther, ClimbsAsFarAsTheModelReachesAndLooksFromThere) {
  planner::SeedOmpl(1);
  models::Truss truth;
  for (int i = 0; i < 5; ++i) {
    const double z = 1.2 + 0.55 * i;
    truth.members.push_back(
        {"p" + std::to_string(i), {-0.6, 0, z}, {0.6, 0, z}, 0.025});
  }
  models::Truss model = truth;
  model.members.pop_back();
  const Eigen::Vector3d goal(0, 0, 3.4);
  ClimbOptions options;
  options.look.emplace().seed = 5;
  const ClimbResult r =
      Climb(truth, model, TwoPoles().start, goal, 0.15, {}, options);
  // no plan on the model: the looks from the start found nothing, so the
  // robot climbed as far as the model reaches
  ASSERT_TRUE(r.plan.found) << r.plan.reason;
  EXPECT_EQ(r.plan.reason.rfind("a plan only as far toward the goal", 0), 0u)
      << r.plan.reason;
  for (const SearchLookRecord& s : r.searches) EXPECT_TRUE(s.added.empty());
  // and looked further from there, found p4 and planned the rest onto it
  ASSERT_FALSE(r.further.empty());
  EXPECT_GT(r.further.front().step, static_cast<int>(r.plan.steps.size()));
  EXPECT_FALSE(r.further.back().added.empty());
  ASSERT_FALSE(r.rest_plans.empty());
  EXPECT_EQ(r.rest_plans.back().why.rfind("a look toward the goal added", 0),
            0u)
      << r.rest_plans.back().why;
  EXPECT_TRUE(r.rest_plans.back().found) << r.rest_plans.back().reason;
  EXPECT_EQ(r.outcome, "success") << r.reason;
  ASSERT_TRUE(r.execution.has_value());
  EXPECT_EQ(r.execution->steps.back().member, "p4");
}

// The jaws closed on the true p1 of ThreePoles at its middle; the model's
// p1 as each case has it. Members are 0.55 m apart, so only p1 is ever
// on the jaws' axis.
TEST(ModelClosedGrasp, TheHeldMemberRunsThroughTheJaws) {
  const ThreePoles poles;
  const models::Member& p1 = poles.truth.members[1];
  ClosedGrasp grasp;
  grasp.gripper = 2;
  grasp.X_WG = models::GraspFrame(p1, 0.6, M_PI / 2);
  grasp.planned = "p1";
  grasp.X_WG1 = models::GraspFrame(poles.truth.members[0], 0.6, M_PI / 2);
  const Eigen::Vector3d centre = grasp.X_WG.translation();
  const tem::TemOptions tem;
  const models::ClimbotParams params;
  auto with_p1 = [&](double off, std::vector<models::Member> pieces) {
    models::Truss model = poles.truth;
    model.members.erase(model.members.begin() + 1);
    for (models::Member& m : pieces) {
      m.a.y() += off;
      m.b.y() += off;
      model.members.push_back(m);
    }
    return model;
  };
  // no cloud: the held member spans the jaws and the pieces it replaced
  const tem::PointCloud no_cloud;
  WeldFact fact;

  // 8 mm off: put on the jaws' axis, its id kept, its length the piece's
  models::Truss model = with_p1(0.008, {p1});
  WeldRecord r =
      ModelClosedGrasp(grasp, 0.025, no_cloud, tem, params, &model, &fact);
  EXPECT_NEAR(r.offset_before, 0.008, 1e-9);
  EXPECT_FALSE(r.added);
  EXPECT_EQ(r.replaced, std::vector<std::string>{"p1"});
  EXPECT_EQ(fact.member, "p1");
  EXPECT_TRUE(fact.merged.empty());
  const models::Member& put = model.MemberById("p1");
  EXPECT_LT(models::DistanceToAxis(centre, put), 1e-9);
  EXPECT_NEAR(std::abs(put.Direction().x()), 1.0, 1e-12);
  EXPECT_NEAR(put.Length(), 1.2, 1e-9);
  EXPECT_EQ(model.members.size(), 3u);

  // 1 mm off: it already runs through the jaws and stays as it was
  model = with_p1(0.001, {p1});
  const models::Member before = model.MemberById("p1");
  r = ModelClosedGrasp(grasp, 0.025, no_cloud, tem, params, &model, &fact);
  EXPECT_NEAR(r.offset_before, 0.001, 1e-9);
  EXPECT_FALSE(r.added);
  EXPECT_TRUE(r.replaced.empty());
  EXPECT_EQ(model.MemberById("p1").a, before.a);
  EXPECT_EQ(model.MemberById("p1").b, before.b);

  // in two pieces cut 0.1 m each side of the jaws (as by a linker): both
  // merged into one member under the planned id; the other id is gone
  models::Member left = p1, right = p1;
  left.b.x() = -0.1;
  right.id = "p1b";
  right.a.x() = 0.1;
  model = with_p1(0.0, {left, right});
  r = ModelClosedGrasp(grasp, 0.025, no_cloud, tem, params, &model, &fact);
  EXPECT_NEAR(r.offset_before, 0.1, 1e-9);  // to the end of piece p1
  EXPECT_EQ(fact.member, "p1");
  EXPECT_EQ(fact.merged, std::vector<std::string>{"p1b"});
  EXPECT_FALSE(model.FindMember("p1b").has_value());
  EXPECT_NEAR(model.MemberById("p1").Length(), 1.2, 1e-9);

  // missing: added under a free id, on the jaws' axis
  model = with_p1(0.0, {});
  r = ModelClosedGrasp(grasp, 0.025, no_cloud, tem, params, &model, &fact);
  EXPECT_TRUE(r.added);
  EXPECT_FALSE(std::isfinite(r.offset_before));
  ASSERT_TRUE(model.FindMember(fact.member).has_value()) << fact.member;
  EXPECT_NE(fact.member, "p1");
  EXPECT_LT(models::DistanceToAxis(centre, model.MemberById(fact.member)),
            1e-9);
  EXPECT_EQ(model.MemberById(fact.member).radius, 0.025);
}

// ClipLinkersAt with the robot straight up from m0 at s = 1 (as in
// ClipLinkersAtStart's test) and a sphere beside its upper arm, 0.8 m up,
// its surface 30 mm from the arm's axis: 12.5 mm into the 85 mm T modules;
// bent 90° at t1 (~0.34 m up), the arm lies level below
// the sphere
TEST(ClipLinkersAt, ShrinksALinkerTheMeasuredBodyOccupies) {
  models::Truss model = OneMember();
  models::Linker over;
  over.id = "n0";
  over.shape = models::LinkerShape::kSphere;
  over.position = {1.0, 0.15, 1.8};
  over.size.x() = 0.12;
  model.linkers = {over};
  const models::ClimbotParams params;
  const Eigen::Isometry3d X_WG1 =
      models::GraspFrame(model.members[0], 1.0, 0.0);
  const models::JointVector q = models::JointVector::Zero();
  EXPECT_EQ(ClipLinkersAt(X_WG1, q, params, &model),
            std::vector<std::string>{"n0"});
  ASSERT_EQ(model.linkers.size(), 1u);
  // shrunk by that depth and the 2 mm clearance, 14.5 mm (MuJoCo's
  // depth, within a millimetre of the geometry's)
  EXPECT_NEAR(model.linkers[0].size.x(), 0.12 - 0.0145, 0.001);
  // the robot there touches no linker of the clipped model
  sim::SceneOptions options;
  options.validate_truss = false;
  sim::World world(sim::BuildScene(model, {"m0", 0.5, 0, 1}, options));
  world.SetRootPose(X_WG1);
  world.SetJointPositions(q);
  world.UpdateCollisions();
  for (const sim::RobotContact& c : world.RobotTrussContacts())
    EXPECT_TRUE(c.is_member) << c.robot_geom << " ~ " << c.truss_object;
  // bent at t1 by 90°, the body leaves the sphere's side: nothing clipped
  model.linkers[0].size.x() = 0.12;
  models::JointVector q_bent = q;
  q_bent[1] = -M_PI / 2;
  const Eigen::Vector3d before = model.linkers[0].size;
  const std::vector<std::string> clipped =
      ClipLinkersAt(X_WG1, q_bent, params, &model);
  EXPECT_TRUE(clipped.empty());
  EXPECT_EQ(model.linkers[0].size, before);
}

// The weld hook is told each grasp that closed, before the next step (and
// after the last), with the jaws where the robot's joints put them: on the
// true member's axis when the model is the truth.
TEST(StepReplanner, TellsTheWeldHookOfEachClosedGrasp) {
  planner::SeedOmpl(1);
  const ThreePoles poles;
  const planner::PlanResult plan =
      planner::PlanClimb(poles.truth, poles.start, poles.goal, 0.15);
  ASSERT_TRUE(plan.found) << plan.reason;
  ASSERT_GE(plan.steps.size(), 2u);
  sim::World world(sim::BuildScene(poles.truth, poles.start, {}), "test");
  StepReplanner replanner(poles.truth, poles.start, plan, {}, {});
  std::vector<ClosedGrasp> told;
  replanner.OnWeld([&](const ClosedGrasp& g) {
    told.push_back(g);
    return WeldFact{g.planned, {}};
  });
  sim::ExecutionOptions options;
  options.before_step = [&](size_t k, const sim::World& w,
                            std::vector<sim::ExecutionStep>* steps) {
    return replanner(k, w, steps);
  };
  const sim::ExecutionResult r = sim::ExecuteClimb(
      world, poles.truth, ExecutionSteps(plan), poles.goal, 0.15, {}, options);
  ASSERT_TRUE(r.success) << r.reason;
  // every grasp, the last one's after the last step
  ASSERT_EQ(told.size(), plan.steps.size());
  const models::ClimbotParams params;
  for (size_t k = 0; k < told.size(); ++k) {
    const ClosedGrasp& g = told[k];
    const planner::PlanStep& p = plan.steps[k];
    EXPECT_EQ(g.step, k);
    EXPECT_EQ(g.gripper, p.swing);
    EXPECT_EQ(g.planned, p.target.member);
    // the robot's belief of its jaws: the planner's tolerances are mm, the
    // servos track to ~0.01 rad, the jaws centre the pole: within 5 mm
    const models::Member& m = poles.truth.MemberById(p.target.member);
    EXPECT_LT(models::DistanceToAxis(g.X_WG.translation(), m), 0.005)
        << "step " << k + 1;
    // and gripper 1's belief places the whole robot consistently
    const Eigen::Isometry3d X_WG =
        g.gripper == 1 ? g.X_WG1 : planner::SwingPose(params, 1, g.X_WG1, g.q);
    EXPECT_LT((X_WG.translation() - g.X_WG.translation()).norm(), 1e-9);
  }
}

// A step that asks t1 to jump 0.5 rad in 10 ms: its servo saturates at its
// force limit and falls behind; the failure names the joint, the servo's
// torque at the limit and the gravity compensation beside it.
TEST(ExecuteClimb, ATrackingErrorSaysWhatTheServoGave) {
  const TwoPoles t;
  sim::World world(sim::BuildScene(t.truth, t.start, {}), "test");
  const models::JointVector q0 = world.JointPositions();
  sim::ExecutionStep step;
  step.swing = 2;
  step.trajectory.t = {0.0, 0.01, 1.0};
  models::JointVector q1 = q0;
  q1[1] += 0.5;
  step.trajectory.q = {q0, q1, q1};
  const models::ClimbotParams params;
  const sim::ExecutionResult r =
      sim::ExecuteClimb(world, t.truth, {step}, t.goal, 0.15, params, {});
  EXPECT_EQ(r.failure_kind, "tracking error") << r.reason;
  EXPECT_EQ(r.reason.rfind("tracking error at step 1: t1 is ", 0), 0u)
      << r.reason;
  // the servo pushes toward the target at its full 150 N·m
  EXPECT_NE(r.reason.find("its servo gives 150.0 N·m (limit 150)"),
            std::string::npos)
      << r.reason;
  EXPECT_NE(r.reason.find("gravity compensation"), std::string::npos)
      << r.reason;
}

TEST(ExecuteClimb, AStepAHookStopsEndsTheClimbBeforeItMoves) {
  const TwoPoles t;
  const planner::PlanResult plan =
      planner::PlanClimb(t.truth, t.start, t.goal, 0.15);
  ASSERT_TRUE(plan.found) << plan.reason;
  sim::World world(sim::BuildScene(t.truth, t.start, {}), "test");
  const models::JointVector q0 = world.JointPositions();
  sim::ExecutionOptions options;
  options.before_step = [](size_t, const sim::World&,
                           std::vector<sim::ExecutionStep>* s) {
    s->front().stop = "no motion at step 1: a test";
    return std::string("kept: a test");
  };
  const sim::ExecutionResult r = sim::ExecuteClimb(
      world, t.truth, ExecutionSteps(plan), t.goal, 0.15, {}, options);
  EXPECT_FALSE(r.success);
  EXPECT_EQ(r.failure_kind, "no motion");
  EXPECT_EQ(r.failed_step, 1);
  EXPECT_EQ(r.reason, "no motion at step 1: a test");
  ASSERT_EQ(r.steps.size(), 1u);
  EXPECT_EQ(r.steps[0].replan, "kept: a test");
  // the swing gripper never left: the joints are where the start put them
  // (1e-3 rad: the servos hold them against gravity)
  EXPECT_LT((world.JointPositions() - q0).cwiseAbs().maxCoeff(), 1e-3);
  EXPECT_TRUE(world.WeldActive(1));
  EXPECT_FALSE(world.WeldActive(2));
}

TEST(LookForMissing, AMemberDeletedFromTheModelIsRefoundByLooking) {
  // p1 missing from the model: no plan on it. The robot turns its free
  // gripper's camera toward the goal from its start, models the pole it
  // sees, plans on that and climbs over
  planner::SeedOmpl(1);
  const TwoPoles t;
  const models::Truss& truth = t.truth;
  models::Truss model = truth;
  model.members.pop_back();
  const models::RobotPlacement& start = t.start;
  const Eigen::Vector3d& goal = t.goal;
  ClimbOptions options;
  options.planner.motion.planning_time = 30;  // the check budgets end calls
  options.look.emplace().seed = 2;
  const ClimbResult r = Climb(truth, model, start, goal, 0.15, {}, options);
  ASSERT_FALSE(r.searches.empty()) << r.reason;
  ASSERT_TRUE(r.plan.found) << r.reason;
  // the member the looks added lies on p1's axis: within 5 mm (the stereo
  // camera's σ at 30 cm is ~1.7 mm; the fit averages thousands of points)
  // and within 2 degrees of level
  const models::Member* added = nullptr;
  for (const SearchLookRecord& s : r.searches) {
    for (const std::string& id : s.added) {
      const models::Member& m = r.start.model.MemberById(id);
      if (models::DistanceToAxis(m.PointAt(0.5 * m.Length()),
                                 truth.members[1]) < 0.005)
        added = &m;
    }
  }
  ASSERT_NE(added, nullptr) << "no added member on p1's axis";
  EXPECT_LT(std::asin(std::abs(added->Direction().z())), 2 * M_PI / 180);
  EXPECT_NEAR(added->radius, 0.025, 0.003);
  EXPECT_EQ(r.outcome, "success") << r.reason;
}

TEST(LookForMissing, NotWhenTheSearchReachedTheGoalsMember) {
  // nothing missing from the model, but a budget of 100 validity checks:
  // the lazy search reaches grasps on the goal's member p2 before it plans
  // any motion (its expansions take a few dozen checks), and the first
  // step's motion (hundreds) spends the budget before the second's, so
  // there is no plan. Looking could not add what the model has: the robot
  // does not look, and the failure says why there is no plan
  const ThreePoles t;
  ClimbOptions options;
  options.planner.max_validity_checks = 100;
  options.look.emplace().seed = 2;
  const ClimbResult r =
      Climb(t.truth, t.truth, t.start, t.goal, 0.15, {}, options);
  ASSERT_FALSE(r.plan.found);
  EXPECT_LE(r.plan.statistics.closest_to_goal, 0.15);
  EXPECT_TRUE(r.searches.empty());
  EXPECT_EQ(r.failure_kind, "no plan");
  EXPECT_NE(r.reason.find("budget of 100 validity checks was spent"),
            std::string::npos)
      << r.reason;
  EXPECT_EQ(r.reason.find("looked"), std::string::npos) << r.reason;
}

}  // namespace
}  // namespace climb::scenarios
