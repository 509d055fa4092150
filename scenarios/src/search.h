#pragma once

// The robot looks for what its model lacks: when no climb can be planned on
// the model, it turns its free gripper's camera toward the goal, into space
// the model does not explain, and adds the members it sees (see
// LookOptions and ClimbResult::searches).

#include <Eigen/Geometry>
#include <functional>
#include <vector>

#include "models/climbot.h"
#include "models/truss.h"
#include "planner/planner.h"
#include "scenarios/climb.h"
#include "sim/world.h"

namespace climb::scenarios::internal {

/// The pose of the gripper holding at `start` as the planner believes it:
/// the robot straight on that grasp of `model`.
Eigen::Isometry3d BelievedStartPose(const models::Truss& model,
                                    const models::RobotPlacement& start,
                                    const models::ClimbotParams& params);

/// A view to look from: the joints, and the point the camera looks at (its
/// optical axis at mid-range).
struct SearchView {
  models::JointVector q{models::JointVector::Zero()};
  Eigen::Vector3d focus{Eigen::Vector3d::Zero()};
};

/// A trajectory's waypoints driven backwards, timed as they were forwards.
sim::JointTrajectory Reversed(const sim::JointTrajectory& forward);

/// Whether the robot may be at joints q (on the model).
using ViewValid = std::function<bool(const models::JointVector& q)>;

/// Candidate views of the free gripper's camera while gripper `holder` holds
/// at X_WH: joint vectors sampled within the limits (seeded), those whose
/// camera and focus lie above the ground and whose image is mostly unknown
/// to `model` (at least half of a 5×5 grid of rays meets no modelled member
/// within range) and where `valid` allows the robot, nearest focus to `goal`
/// first, foci at least 0.15 m apart. At most `count`.
std::vector<SearchView> SearchViews(const models::ClimbotParams& params,
                                    int holder, const Eigen::Isometry3d& X_WH,
                                    const models::Truss& model,
                                    const sensors::HandCamera& camera,
                                    const Eigen::Vector3d& goal, int count,
                                    std::uint64_t seed, const ViewValid& valid);

/// Looks from the views of SearchViews in turn, while `world`'s robot holds
/// on at its start (`start` as matched onto `*model`): plans a free motion on
/// the model to each view, drives it in `world` (stopping at a touch of the
/// truss), takes the camera's frames and drives back. After each look the
/// members that all its looks' points show and the model lacked
/// (tem::FindUnmodelledMembers) are modelled afresh and put in `*model`; it
/// then calls `replan` and stops when that returns true.
/// `truth` renders the frames only.
std::vector<SearchLookRecord> LookForMissing(
    sim::World& world, const models::Truss& truth, models::Truss* model,
    const models::RobotPlacement& start, const Eigen::Vector3d& goal,
    const models::ClimbotParams& params, const planner::PlannerOptions& plan,
    const LookOptions& options, const std::function<bool()>& replan);

}  // namespace climb::scenarios::internal
