#include "sim/execution.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>
#include <utility>

#include "models/check.h"
#include "sim/scene.h"

namespace climb::sim {

namespace {

constexpr const char* kScope = "ExecutionOptions";

double Millimetres(double metres) { return metres * 1e3; }

}  // namespace

void ExecutionOptions::Validate() const {
  models::RequireField(capture.radial > 0 && capture.radial < 0.5, kScope,
                       "capture.radial", capture.radial, "0 < m < 0.5");
  models::RequireField(capture.angle > 0 && capture.angle < M_PI / 2, kScope,
                       "capture.angle", capture.angle, "0 < rad < π/2");
  models::RequireField(settle_time >= 0 && settle_time <= 10, kScope,
                       "settle_time", settle_time, "0..10 s");
  models::RequireField(grasp_time >= 0 && grasp_time <= 10, kScope,
                       "grasp_time", grasp_time, "0..10 s");
  models::RequireField(start_settle >= 0 && start_settle <= 10, kScope,
                       "start_settle", start_settle, "0..10 s");
  models::RequireField(contact_zone >= 0 && contact_zone < 0.5, kScope,
                       "contact_zone", contact_zone, "0 <= m < 0.5");
  models::RequireField(collision_depth >= 0 && collision_depth < 0.1, kScope,
                       "collision_depth", collision_depth, "0 <= m < 0.1");
  models::RequireField(max_tracking_error > 0 && max_tracking_error <= M_PI,
                       kScope, "max_tracking_error", max_tracking_error,
                       "0 < rad <= π");
  models::RequireField(joint_limit_margin >= 0 && joint_limit_margin < 1,
                       kScope, "joint_limit_margin", joint_limit_margin,
                       "0 <= rad < 1");
  models::RequireField(frame_period > 0 && frame_period <= 10, kScope,
                       "frame_period", frame_period, "0 < s <= 10");
}

CaptureCheck CheckCapture(const models::Truss& truss,
                          const Eigen::Isometry3d& X_WG,
                          const models::ClimbotParams& params,
                          const CaptureTolerance& tolerance) {
  CaptureCheck check;
  const Eigen::Vector3d p = X_WG.translation();
  double best = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < truss.members.size(); ++i) {
    double s = 0;
    const double d = models::DistanceToAxis(p, truss.members[i], &s);
    if (d < best) {
      best = d;
      check.member = static_cast<int>(i);
      check.s = s;
    }
  }
  if (check.member < 0) {
    check.why = "the truss has no members";
    return check;
  }
  const models::Member& m = truss.members[static_cast<size_t>(check.member)];
  const Eigen::Vector3d axis = m.Direction();
  const double along = (p - m.a).dot(axis);
  check.radial = (p - m.a - along * axis).norm();
  const double cosine = std::abs(X_WG.linear().col(0).dot(axis));
  check.angle = std::acos(std::min(1.0, cosine));
  const double diameter = 2 * m.radius;
  if (along < 0 || along > m.Length()) {
    const double beyond = along < 0 ? -along : along - m.Length();
    check.why =
        fmt::format("grasp centre {:.0f} mm beyond end {} of the member",
                    Millimetres(beyond), along < 0 ? 'a' : 'b');
  } else if (check.radial > tolerance.radial) {
    check.why =
        fmt::format("{:.0f} mm radial offset (tolerance {:.0f} mm)",
                    Millimetres(check.radial), Millimetres(tolerance.radial));
  } else if (check.angle > tolerance.angle) {
    check.why = fmt::format(
        "{:.1f}° between the jaws and the member axis (tolerance {:.1f}°)",
        check.angle * 180 / M_PI, tolerance.angle * 180 / M_PI);
  } else if (diameter < params.min_pole_diameter ||
             diameter > params.max_pole_diameter) {
    check.why = fmt::format(
        "diameter {:.0f} mm outside the gripper's {:.0f}–{:.0f} mm",
        Millimetres(diameter), Millimetres(params.min_pole_diameter),
        Millimetres(params.max_pole_diameter));
  } else {
    check.captured = true;
  }
  return check;
}

namespace {

// throws for a step ExecuteClimb cannot run: no swing gripper, a broken
// trajectory or an approach beyond it
void ValidateSteps(const std::vector<ExecutionStep>& steps) {
  for (const ExecutionStep& step : steps) {
    if (step.swing != 1 && step.swing != 2) {
      throw std::invalid_argument(fmt::format(
          "ExecuteClimb: swing gripper {} is not 1 or 2", step.swing));
    }
    step.trajectory.Validate();
    if (step.approach_start >= static_cast<int>(step.trajectory.q.size())) {
      throw std::invalid_argument(fmt::format(
          "ExecuteClimb: approach_start {} is beyond the trajectory's {} "
          "waypoints",
          step.approach_start, step.trajectory.q.size()));
    }
  }
}

// throws for what ExecuteClimb cannot run: bad options, a world without the
// robot, or a step ValidateSteps refuses
void ValidateClimb(const World& world, const std::vector<ExecutionStep>& steps,
                   const ExecutionOptions& options) {
  options.Validate();
  if (!world.has_robot())
    throw std::invalid_argument("ExecuteClimb: the world has no robot");
  ValidateSteps(steps);
}

// the part of `t` from waypoint `from` on (times from 0), or up to it
JointTrajectory Part(const JointTrajectory& t, size_t from, bool rest) {
  JointTrajectory part;
  const size_t begin = rest ? from : 0, end = rest ? t.q.size() : from + 1;
  for (size_t i = begin; i < end; ++i) {
    part.t.push_back(t.t[i] - t.t[begin]);
    part.q.push_back(t.q[i]);
  }
  return part;
}

// One climb in progress: the frame clock, the checks made at every physics
// step and the result they fill. A class because the monitor callback, the
// grasp and the goal check all share that state. Run once per object.
class ClimbRun {
 public:
  ClimbRun(World& world, const models::Truss& truth,
           const models::ClimbotParams& params, const ExecutionOptions& options)
      : world_(world), truth_(truth), params_(params), options_(options) {}

  // the start settle, the steps until the first failure, the goal check
  ExecutionResult Run(std::vector<ExecutionStep> steps,
                      const Eigen::Vector3d& goal, double goal_tolerance);

 private:
  void Start();
  bool BeforeStep(size_t k, std::vector<ExecutionStep>* steps,
                  StepRecord* record);
  bool RunStep(size_t k, std::vector<ExecutionStep>* steps,
               const StepRecord* hooked = nullptr);
  TrackingSummary Follow(size_t k, ExecutionStep* step, StepRecord* record);
  bool Monitor(int number, int swing, const models::JointVector& q_ref,
               StepRecord* record);
  bool CheckTracking(int number, const models::JointVector& q,
                     const models::JointVector& q_ref, StepRecord* record);
  bool CheckJointLimits(int number, const models::JointVector& q);
  bool CheckContacts(int number, int swing, StepRecord* record);
  bool Close(int number, int swing, double t_step, StepRecord* record);
  void CheckGoal(const Eigen::Vector3d& goal, double goal_tolerance);
  void Frame();
  void Advance(double seconds);
  void Fail(const std::string& kind, int step, const std::string& member,
            const std::string& reason);

  World& world_;
  const models::Truss& truth_;
  const models::ClimbotParams& params_;
  const ExecutionOptions& options_;
  ExecutionResult result_;
  double next_frame_{0};  // simulated time of the next on_frame call (s)
  ExecutionFrame frame_;  // what on_frame is told about the climb
  // origin of the last grasp frame G closed (the start grasp before the first)
  Eigen::Vector3d p_WG_last_{Eigen::Vector3d::Zero()};
};

ExecutionResult ClimbRun::Run(std::vector<ExecutionStep> steps,
                              const Eigen::Vector3d& goal,
                              double goal_tolerance) {
  frame_.steps = static_cast<int>(steps.size());
  Start();
  p_WG_last_ = world_.GraspPose(world_.WeldActive(1) ? 1 : 2).translation();
  // the hook before a step may change the steps after it, and after the
  // last it may add more
  for (size_t k = 0; result_.failure_kind.empty(); ++k) {
    StepRecord hooked;
    const bool after_last = k == steps.size();
    if (after_last &&
        (!options_.before_step || !BeforeStep(k, &steps, &hooked)))
      break;
    if (!RunStep(k, &steps, after_last ? &hooked : nullptr)) break;
  }
  CheckGoal(goal, goal_tolerance);
  return std::move(result_);
}

// gravity compensation as asked, the servos hold where the robot is, the
// first frame, then the robot settles on its start grasp
void ClimbRun::Start() {
  world_.SetGravityCompensation(options_.gravity_compensation);
  world_.SetJointTargets(world_.JointPositions());
  // frames at multiples of frame_period after the start
  next_frame_ = world_.time();
  Frame();
  Advance(options_.start_settle);
}

// closed loop: the before_step hook on the steps from k on, while the robot
// rests where the last step left it; the steps it leaves replace them
// (throws for one ValidateSteps refuses). False when it left none.
bool ClimbRun::BeforeStep(size_t k, std::vector<ExecutionStep>* steps,
                          StepRecord* record) {
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<ExecutionStep> rest(steps->begin() + static_cast<long>(k),
                                  steps->end());
  record->replan = options_.before_step(k, world_, &rest);
  result_.replan_seconds +=
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
          .count();
  ValidateSteps(rest);
  steps->resize(k);
  steps->insert(steps->end(), rest.begin(), rest.end());
  frame_.steps = static_cast<int>(steps->size());
  return !rest.empty();
}

// step k of *steps (re-plan, release, follow, close), recorded; false when
// the climb ends at this step. `hooked`: the record of a before_step call
// already made for it
bool ClimbRun::RunStep(size_t k, std::vector<ExecutionStep>* steps,
                       const StepRecord* hooked) {
  const int number = static_cast<int>(k) + 1;
  StepRecord record = hooked ? *hooked : StepRecord{};
  if (!hooked && options_.before_step && !BeforeStep(k, steps, &record))
    return false;
  ExecutionStep step = (*steps)[k];
  record.swing = step.swing;
  if (!step.stop.empty()) {
    Fail("no motion", number, "", step.stop);
    result_.steps.push_back(record);
    return false;
  }
  frame_.step = number;
  frame_.swing = step.swing;
  frame_.target = step.planned_target;
  const double t_step = world_.time();
  if (world_.WeldActive(step.swing)) world_.Release(step.swing);

  const TrackingSummary followed = Follow(k, &step, &record);
  record.simulated_seconds = world_.time() - t_step;
  result_.max_tracking_error =
      std::max(result_.max_tracking_error, record.max_tracking_error);

  // a stopped step ends the climb without closing the gripper
  const bool closed =
      !followed.stopped && Close(number, step.swing, t_step, &record);
  result_.steps.push_back(record);
  return closed;
}

// follows the step's trajectory, checked at every physics step; with a
// before_approach hook, in two parts: to the approach's start, where the
// robot holds still and the hook may replace the rest, then the rest
TrackingSummary ClimbRun::Follow(size_t k, ExecutionStep* step,
                                 StepRecord* record) {
  const int number = static_cast<int>(k) + 1;
  auto monitor = [&](const models::JointVector& q_ref) {
    return Monitor(number, step->swing, q_ref, record);
  };
  TrackingOptions tracking;
  tracking.settle_time = options_.settle_time;
  const int split = step->approach_start;
  if (!options_.before_approach || split <= 0)
    return FollowTrajectory(world_, step->trajectory, tracking, monitor);
  const TrackingSummary to_look = FollowTrajectory(
      world_, Part(step->trajectory, split, false), tracking, monitor);
  if (to_look.stopped) return to_look;
  ExecutionStep rest = *step;
  rest.trajectory = Part(step->trajectory, split, true);
  rest.approach_start = -1;
  const auto t0 = std::chrono::steady_clock::now();
  record->look = options_.before_approach(k, world_, &rest);
  result_.replan_seconds +=
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
          .count();
  if (!rest.stop.empty()) {
    Fail("no motion", number, "", rest.stop);
    TrackingSummary stopped = to_look;
    stopped.stopped = true;
    return stopped;
  }
  rest.trajectory.Validate();
  *step = rest;
  TrackingSummary summary =
      FollowTrajectory(world_, step->trajectory, tracking, monitor);
  summary.duration += to_look.duration;
  summary.steps += to_look.steps;
  summary.max_error = std::max(summary.max_error, to_look.max_error);
  return summary;
}

// every physics step: a frame when due, then tracking error, joint limits
// and contacts; false (after Fail) stops the step at the first failure
bool ClimbRun::Monitor(int number, int swing, const models::JointVector& q_ref,
                       StepRecord* record) {
  Frame();
  const models::JointVector q = world_.JointPositions();
  return CheckTracking(number, q, q_ref, record) &&
         CheckJointLimits(number, q) && CheckContacts(number, swing, record);
}

// the worst joint's |q − q_ref|, kept as the step's maximum; false beyond
// options.max_tracking_error
bool ClimbRun::CheckTracking(int number, const models::JointVector& q,
                             const models::JointVector& q_ref,
                             StepRecord* record) {
  const double err = (q - q_ref).cwiseAbs().maxCoeff();
  record->max_tracking_error = std::max(record->max_tracking_error, err);
  if (err > options_.max_tracking_error) {
    int j = 0;
    (q - q_ref).cwiseAbs().maxCoeff(&j);
    // what the joint's servo and the gravity compensation gave: a servo at
    // its force limit cannot follow (the motion asks for more torque)
    const bool t_joint = j >= 1 && j <= 3;
    const double limit =
        t_joint ? params_.t_force_limit : params_.i_force_limit;
    Fail("tracking error", number, "",
         fmt::format("tracking error at step {}: {} is {:.3f} rad from its "
                     "reference (limit {:.3f}); its servo gives {:.1f} N·m "
                     "(limit {:.0f}), gravity compensation {:.1f} N·m",
                     number, params_.joint_names[j], err,
                     options_.max_tracking_error, world_.ServoTorques()[j],
                     limit, world_.compensation_torques()[j]));
    return false;
  }
  return true;
}

// false when a limited joint is beyond its range by more than the margin
bool ClimbRun::CheckJointLimits(int number, const models::JointVector& q) {
  for (int j = 0; j < 5; ++j) {
    const models::JointLimit& lim = params_.limits[j];
    if (lim.limited && (q[j] < lim.lower - options_.joint_limit_margin ||
                        q[j] > lim.upper + options_.joint_limit_margin)) {
      Fail("joint limit", number, "",
           fmt::format("joint limit at step {}: {} = {:.3f} rad outside "
                       "[{:.2f}, {:.2f}]",
                       number, params_.joint_names[j], q[j], lim.lower,
                       lim.upper));
      return false;
    }
  }
  return true;
}

// robot–truss contacts: grasp contacts and shallow touches are counted, any
// other contact is a collision (false)
bool ClimbRun::CheckContacts(int number, int swing, StepRecord* record) {
  const Eigen::Vector3d p_swing = world_.GraspPose(swing).translation();
  for (const RobotContact& c : world_.RobotTrussContacts()) {
    if (c.gripper == swing && c.is_member) {
      // grasping or releasing: the centre is at that member's axis
      const auto index = truth_.FindMember(c.truss_object);
      if (index && models::DistanceToAxis(p_swing, truth_.members[*index]) <=
                       options_.contact_zone) {
        ++record->touches;
        continue;
      }
    }
    if (c.penetration <= options_.collision_depth) {
      ++record->touches;
      continue;
    }
    const std::string what = c.is_member ? c.truss_object
                             : c.truss_object == kGroundName
                                 ? std::string("the ground")
                                 : "linker " + c.truss_object;
    Fail("collision", number, c.is_member ? c.truss_object : "",
         fmt::format("collision with {} during step {} ({}, {:.1f} mm deep)",
                     what, number, c.robot_geom, Millimetres(c.penetration)));
    return false;
  }
  return true;
}

// closes the swing gripper only on a true member within tolerance, then the
// fingers close while both hold; false (a missed grasp) otherwise
bool ClimbRun::Close(int number, int swing, double t_step, StepRecord* record) {
  const Eigen::Isometry3d X_WS = world_.GraspPose(swing);
  const CaptureCheck capture =
      CheckCapture(truth_, X_WS, params_, options_.capture);
  record->radial_offset = capture.radial;
  record->angle_offset = capture.angle;
  record->s = capture.s;
  if (!capture.captured) {
    const std::string member =
        capture.member >= 0
            ? truth_.members[static_cast<size_t>(capture.member)].id
            : "";
    Fail("missed grasp", number, member,
         fmt::format("missed grasp at step {} on member {}: {}", number,
                     member.empty() ? "(none)" : member, capture.why));
    return false;
  }
  const models::Member& held =
      truth_.members[static_cast<size_t>(capture.member)];
  record->member = held.id;
  result_.max_radial_offset =
      std::max(result_.max_radial_offset, capture.radial);
  world_.Grasp(swing, record->member,
               options_.self_centring ? std::optional<Eigen::Isometry3d>(
                                            models::CentreOnAxis(held, X_WS))
                                      : std::nullopt);
  Advance(options_.grasp_time);
  p_WG_last_ = X_WS.translation();
  record->simulated_seconds = world_.time() - t_step;
  return true;
}

// a grasp is only known to the capture tolerance: the planner put it within
// goal_tolerance on its model, the jaws within capture.radial
void ClimbRun::CheckGoal(const Eigen::Vector3d& goal, double goal_tolerance) {
  result_.goal_distance = (p_WG_last_ - goal).norm();
  const double tolerance = goal_tolerance + options_.capture.radial;
  if (!result_.failure_kind.empty()) return;
  if (result_.goal_distance > tolerance) {
    Fail("goal not reached", -1, "",
         fmt::format("goal not reached: the last grasp is {:.3f} m from the "
                     "goal (tolerance {:.3f} m + {:.3f} m capture)",
                     result_.goal_distance, goal_tolerance,
                     options_.capture.radial));
  } else {
    result_.success = true;
  }
}

// calls on_frame when a frame is due
void ClimbRun::Frame() {
  if (options_.on_frame && world_.time() >= next_frame_ - 1e-9) {
    for (int g = 1; g <= 2; ++g)
      frame_.held[g - 1] = world_.HeldMember(g).value_or("");
    options_.on_frame(world_, frame_);
    next_frame_ += options_.frame_period;
  }
}

// `seconds` of physics steps, with frames
void ClimbRun::Advance(double seconds) {
  const int n = static_cast<int>(std::lround(seconds / world_.timestep()));
  for (int i = 0; i < n; ++i) {
    world_.Step();
    Frame();
  }
}

// records the first failure; the climb ends after it
void ClimbRun::Fail(const std::string& kind, int step,
                    const std::string& member, const std::string& reason) {
  result_.failure_kind = kind;
  result_.failed_step = step;
  result_.failure_member = member;
  result_.reason = reason;
}

}  // namespace

ExecutionResult ExecuteClimb(World& world, const models::Truss& truth,
                             const std::vector<ExecutionStep>& steps,
                             const Eigen::Vector3d& goal, double goal_tolerance,
                             const models::ClimbotParams& params,
                             const ExecutionOptions& options) {
  ValidateClimb(world, steps, options);
  const auto wall_start = std::chrono::steady_clock::now();
  const double t_start = world.time();
  ExecutionResult result =
      ClimbRun(world, truth, params, options).Run(steps, goal, goal_tolerance);
  result.simulated_seconds = world.time() - t_start;
  result.wall_seconds = std::chrono::duration<double>(
                            std::chrono::steady_clock::now() - wall_start)
                            .count();
  return result;
}

}  // namespace climb::sim
