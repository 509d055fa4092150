#include "scenarios/climb.h"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <utility>

#include "sim/world.h"

namespace climb::scenarios {

namespace {

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since)
      .count();
}

}  // namespace

StartMatch MatchStart(const models::Truss& truth,
                      const sim::RobotPlacement& start,
                      const models::Truss& model, double max_offset) {
  StartMatch match;
  match.model = model;
  const models::Member& held = truth.MemberById(start.member);
  const Eigen::Isometry3d X_WG = models::GraspFrame(held, start.s, start.angle);
  const Eigen::Vector3d p = X_WG.translation();
  size_t best = model.members.size();
  double best_distance = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < model.members.size(); ++i) {
    const models::Member& m = model.members[i];
    const double d = models::SegmentDistance(p, p, m.a, m.b);
    if (d < best_distance) {
      best_distance = d;
      best = i;
    }
  }
  if (best == model.members.size()) {
    match.reason = "the truss model has no members";
    return match;
  }
  models::Member& m = match.model.members[best];
  if (best_distance > max_offset) {
    match.reason = fmt::format(
        "no modelled member within {:.0f} mm of the start grasp on {} "
        "(nearest: {}, {:.0f} mm)",
        max_offset * 1e3, start.member, m.id, best_distance * 1e3);
    return match;
  }
  // orient it like the true member: the grasp frame's x runs a → b
  const Eigen::Vector3d x_true = X_WG.linear().col(0);
  if (m.Direction().dot(x_true) < 0) std::swap(m.a, m.b);
  const Eigen::Vector3d axis = m.Direction();
  const double s = std::clamp((p - m.a).dot(axis), 0.0, m.Length());
  // the angle whose frame z is nearest the true approach axis z
  const Eigen::Vector3d e0 = models::ReferencePerpendicular(axis);
  const Eigen::Vector3d e1 = axis.cross(e0);
  const Eigen::Vector3d z_true = X_WG.linear().col(2);
  match.found = true;
  match.placement = start;
  match.placement.member = m.id;
  match.placement.s = s;
  match.placement.angle = std::atan2(z_true.dot(e1), z_true.dot(e0));
  match.offset = best_distance;
  match.angle = std::acos(std::min(1.0, std::abs(axis.dot(x_true))));
  return match;
}

std::vector<sim::ExecutionStep> ExecutionSteps(
    const planner::PlanResult& plan) {
  std::vector<sim::ExecutionStep> steps;
  for (const planner::PlanStep& p : plan.steps) {
    sim::ExecutionStep step;
    step.swing = p.swing;
    step.trajectory.t = p.t;
    step.trajectory.q = p.q;
    step.planned_target =
        fmt::format("{} at s = {:.3f} m", p.target.member, p.target.s);
    steps.push_back(std::move(step));
  }
  return steps;
}

ClimbResult Climb(const models::Truss& truth, const models::Truss& model,
                  const sim::RobotPlacement& start, const Eigen::Vector3d& goal,
                  double goal_tolerance, const models::ClimbotParams& params,
                  const ClimbOptions& options) {
  ClimbResult result;
  auto t = std::chrono::steady_clock::now();
  result.start = MatchStart(truth, start, model, options.max_start_offset);
  if (!result.start.found) {
    result.outcome = "failure";
    result.failure_kind = "no plan";
    result.reason = "no plan: " + result.start.reason;
    result.plan.reason = result.reason;
    return result;
  }
  result.plan =
      planner::PlanClimb(result.start.model, result.start.placement, goal,
                         goal_tolerance, params, options.planner);
  result.plan_seconds = Seconds(t);
  if (!result.plan.found) {
    result.outcome = "failure";
    result.failure_kind = "no plan";
    result.reason = result.plan.reason.rfind("no plan", 0) == 0
                        ? result.plan.reason
                        : "no plan: " + result.plan.reason;
    return result;
  }

  // execute in the TRUE scene, the robot at its true start grasp
  t = std::chrono::steady_clock::now();
  sim::SceneOptions scene = options.scene;
  scene.robot = params;
  sim::World world(sim::BuildScene(truth, start, scene), "true scene");
  result.execution =
      sim::ExecuteClimb(world, truth, ExecutionSteps(result.plan), goal,
                        goal_tolerance, params, options.execution);
  result.execute_seconds = Seconds(t);
  const sim::ExecutionResult& e = *result.execution;
  result.outcome = e.success ? "success" : "failure";
  result.failure_kind = e.failure_kind;
  result.failed_step = e.failed_step;
  result.failure_member = e.failure_member;
  result.reason = e.reason;
  return result;
}

}  // namespace climb::scenarios
