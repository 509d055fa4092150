#include "planner/planner.h"

#include "grasp_search.h"
#include "models/check.h"

namespace climb::planner {
namespace {

constexpr const char* kScope = "planner";

}  // namespace

void PlannerOptions::Validate() const {
  grasps.Validate();
  motion.Validate();
  models::RequireField(time_limit > 0 && time_limit <= 3600, kScope,
                       "time_limit", time_limit, "0 < seconds <= 3600");
  models::RequireField(max_validity_checks > 0, kScope, "max_validity_checks",
                       static_cast<double>(max_validity_checks), "> 0");
  models::RequireField(max_expansions > 0, kScope, "max_expansions",
                       max_expansions, "> 0");
  models::RequireField(min_step >= 0 && min_step <= 2, kScope, "min_step",
                       min_step, "0 <= metres <= 2");
  models::RequireField(heuristic_weight >= 1 && heuristic_weight <= 100, kScope,
                       "heuristic_weight", heuristic_weight,
                       "1 <= weight <= 100");
  models::RequireField(first_call_checks >= 0, kScope, "first_call_checks",
                       first_call_checks, ">= 0 (0: the motion's max_checks)");
  models::RequireField(deferred_cost >= 0 && deferred_cost <= 100, kScope,
                       "deferred_cost", deferred_cost, "0 <= steps <= 100");
  models::RequireField(motion_cost >= 0 && motion_cost <= 0.1, kScope,
                       "motion_cost", motion_cost,
                       "0 <= cost per radian <= 0.1 (a step costs 1)");
}

PlanResult PlanClimb(const models::Truss& truss,
                     const models::RobotPlacement& start,
                     const Eigen::Vector3d& goal, double goal_tolerance,
                     const models::ClimbotParams& params,
                     const PlannerOptions& options) {
  return internal::GraspSearch(truss, start, goal, goal_tolerance, params,
                               options)
      .Run();
}

PlanResult PlanClimbFrom(const models::Truss& truss, const HeldStart& start,
                         const Eigen::Vector3d& goal, double goal_tolerance,
                         const models::ClimbotParams& params,
                         const PlannerOptions& options) {
  return internal::GraspSearch(truss, start, goal, goal_tolerance, params,
                               options)
      .Run();
}

}  // namespace climb::planner
