#pragma once

#include <Eigen/Core>
#include <array>
#include <functional>
#include <string>
#include <vector>

#include "models/climbot.h"
#include "models/truss.h"
#include "sim/world.h"

namespace climb::sim {

/// When a closing gripper holds a member: its grasp centre within `radial`
/// of the member's axis (and between the member's ends), its jaws (the grasp
/// frame's x axis) within `angle` of the axis, and the member's diameter in
/// the gripper's range.
struct CaptureTolerance {
  double radial{0.010};            // m
  double angle{5.0 * M_PI / 180};  // rad
};

struct ExecutionStep;

/// What the climb is doing when ExecutionOptions::on_frame is called (for a
/// video's caption).
struct ExecutionFrame {
  int step{0};         // 1-based step under way; 0 while settling on the start
  int steps{0};        // steps in the plan
  int swing{0};        // the gripper moving in this step (1 or 2); 0 before
  std::string target;  // ExecutionStep::planned_target of this step
  /// the true member each gripper holds (g1, g2), "" when open
  std::array<std::string, 2> held;
};

struct ExecutionOptions {
  CaptureTolerance capture;
  /// Held at the last waypoint of each step before the gripper closes (s).
  double settle_time{0.3};
  /// After a weld: the fingers close while both grippers hold (s).
  double grasp_time{0.2};
  /// The closing jaws centre the pole (V-shaped jaws do): the weld is made
  /// at the grasp frame moved onto the member's axis and turned to it (the
  /// radial offset and the jaw tilt, both within the capture tolerance,
  /// removed; the position along the axis and the angle around it kept).
  /// Off: welded exactly where the gripper stopped.
  bool self_centring{true};
  /// Before the first step: the robot settles on its start grasp (s).
  double start_settle{0.3};
  /// Contact between the swing gripper and a member is part of grasping or
  /// releasing it (not a collision) while the grasp centre is within this
  /// distance of that member's axis: the open fingers reach 76 mm from the
  /// centre, so a gripper that arrives (or leaves) a little off the axis
  /// brushes a pole of up to 40 mm radius from 0.12 m on. Whether it then
  /// holds is the capture check's verdict, as on the real robot; contacts
  /// with linkers, the ground or other parts of the robot are collisions.
  double contact_zone{0.12};
  /// A contact deeper than this is a collision (m); shallower touches are
  /// counted and reported but do not end the climb. 1 mm is below the
  /// planner's validity resolution, so only real interpenetration ends it.
  double collision_depth{0.001};
  /// Largest allowed |q − q_ref| of any joint while following a step (rad):
  /// the servos lag ~v·damping/kp ≈ 0.01 rad at the planned speeds.
  double max_tracking_error{0.1};
  /// A joint beyond its limit by more than this is a failure (rad).
  double joint_limit_margin{0.01};
  /// Feed-forward gravity torques on the joints
  /// (World::SetGravityCompensation).
  bool gravity_compensation{true};
  /// Called every `frame_period` simulated seconds (e.g. to render a video;
  /// its time counts in ExecutionResult::wall_seconds). Off when empty.
  std::function<void(World&, const ExecutionFrame&)> on_frame;
  double frame_period{0.04};
  /// Called before step `index` (0-based) while the robot rests as the
  /// previous step left it, both grippers holding (the start grasp alone
  /// before the first), with the steps still to run: (*steps)[0] is step
  /// `index`. It may change that step (e.g. re-plan it from the measured
  /// joints, World::JointPositions) or replace them all (e.g. by a plan
  /// made afresh from where the robot holds); left empty, the climb ends
  /// here and the goal check decides. It is called once more after the
  /// last step, with `index` the number of steps and no steps left: steps
  /// it adds then run on (e.g. to look further from where the robot got).
  /// Its return value is recorded as StepRecord::replan. Off when empty.
  std::function<std::string(size_t index, const World& world,
                            std::vector<ExecutionStep>* steps)>
      before_step;
  /// Called in step `index` (0-based) when the swing gripper has followed
  /// its trajectory to ExecutionStep::approach_start and held there for
  /// settle_time, before the final approach: the robot may look (render
  /// from `world`; the hook must leave its state as it found it) and replace
  /// `rest`, the rest of the step from that waypoint with times from 0 (e.g.
  /// a new approach from the measured joints to a corrected grasp). Its
  /// return value is recorded as StepRecord::look. Off when empty, and for
  /// steps without an approach_start.
  std::function<std::string(size_t index, World& world, ExecutionStep* rest)>
      before_approach;

  /// Throws std::invalid_argument naming the field, value and allowed range.
  void Validate() const;
};

/// One planned step: the swing gripper leaves its member (if it holds one),
/// follows `trajectory` while the other gripper holds, and closes.
struct ExecutionStep {
  int swing{2};
  JointTrajectory trajectory;
  /// What the planner meant to grasp (for messages, e.g. "m3 at s = 0.45").
  std::string planned_target;
  /// Waypoint of `trajectory` where the final approach starts (see
  /// ExecutionOptions::before_approach); −1 for none.
  int approach_start{-1};
  /// Set by a hook (before_step, before_approach) that finds the step can
  /// no longer run as planned: the climb ends there, before the robot moves
  /// on, as a "no motion" failure with this reason.
  std::string stop;
};

struct StepRecord {
  int swing{2};
  std::string member;       // the true member grasped ("" when missed)
  double radial_offset{0};  // grasp centre to the nearest member's axis (m)
  double angle_offset{0};   // jaws to that axis (rad)
  double s{0};              // grasp centre's position along it from a (m)
  double simulated_seconds{0};
  double max_tracking_error{0};  // rad
  int touches{0};      // shallow or grasp contacts seen during the step
  std::string replan;  // what ExecutionOptions::before_step said ("" = none)
  std::string look;    // what ExecutionOptions::before_approach said
};

struct ExecutionResult {
  bool success{false};
  /// "" on success, else "missed grasp", "collision", "tracking error",
  /// "joint limit", "no motion" (ExecutionStep::stop) or "goal not
  /// reached".
  std::string failure_kind;
  int failed_step{-1};            // 1-based step of the failure, −1 if none
  std::string failure_member;     // the member involved, if any
  std::string reason;             // one line, e.g. "missed grasp at step 3 on
                                  // member m4: 23 mm radial offset"
  std::vector<StepRecord> steps;  // the steps attempted
  double simulated_seconds{0};
  double wall_seconds{0};  // everything, before_step included
  double replan_seconds{
      0};  // of wall_seconds, in ExecutionOptions::before_step
  double max_tracking_error{0};  // rad
  double max_radial_offset{0};   // m, over the grasps made
  double goal_distance{0};       // last grasp centre to the goal (m)
};

/// Executes `steps` in `world` (a scene of the TRUE truss `truth`, the robot
/// at its start grasp, e.g. from BuildScene) with gravity on: the position
/// servos follow each step's joint trajectory from wherever the robot really
/// is; at the end the swing gripper closes only if it is within
/// options.capture of a true member (then it is welded there), else the
/// climb fails with a missed grasp. Unplanned robot–truss contacts, tracking
/// error and joint limits are monitored at every physics step; the first
/// failure ends the climb. After the last step the gripper that closed must
/// lie within `goal_tolerance` (+ options.capture.radial) of `goal`. A failed
/// climb is a result, not an exception; throws std::invalid_argument for bad
/// options, a world without the robot or a trajectory that breaks
/// JointTrajectory's rules.
ExecutionResult ExecuteClimb(World& world, const models::Truss& truth,
                             const std::vector<ExecutionStep>& steps,
                             const Eigen::Vector3d& goal, double goal_tolerance,
                             const models::ClimbotParams& params = {},
                             const ExecutionOptions& options = {});

/// Where a gripper would close: the member nearest to a grasp pose X_WG and
/// the offsets that CaptureTolerance bounds.
struct CaptureCheck {
  int member{-1};  // index into truss.members, −1 when there is none
  double radial{0}, angle{0}, s{0};
  bool captured{false};
  std::string why;  // when not captured: "23 mm radial offset", ...
};
CaptureCheck CheckCapture(const models::Truss& truss,
                          const Eigen::Isometry3d& X_WG,
                          const models::ClimbotParams& params,
                          const CaptureTolerance& tolerance);

}  // namespace climb::sim
