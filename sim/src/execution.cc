#include "sim/execution.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>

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

ExecutionResult ExecuteClimb(World& world, const models::Truss& truth,
                             const std::vector<ExecutionStep>& steps,
                             const Eigen::Vector3d& goal, double goal_tolerance,
                             const models::ClimbotParams& params,
                             const ExecutionOptions& options) {
  options.Validate();
  if (!world.has_robot())
    throw std::invalid_argument("ExecuteClimb: the world has no robot");
  for (const ExecutionStep& step : steps) {
    if (step.swing != 1 && step.swing != 2) {
      throw std::invalid_argument(fmt::format(
          "ExecuteClimb: swing gripper {} is not 1 or 2", step.swing));
    }
    step.trajectory.Validate();
  }
  const auto wall_start = std::chrono::steady_clock::now();
  const double t_start = world.time();
  ExecutionResult result;
  world.SetGravityCompensation(options.gravity_compensation);
  world.SetJointTargets(world.JointPositions());
  // frames at multiples of frame_period after the start
  double next_frame = world.time();
  auto frame = [&] {
    if (options.on_frame && world.time() >= next_frame - 1e-9) {
      options.on_frame(world);
      next_frame += options.frame_period;
    }
  };
  auto advance = [&](double seconds) {
    const int n = static_cast<int>(std::lround(seconds / world.timestep()));
    for (int i = 0; i < n; ++i) {
      world.Step();
      frame();
    }
  };
  frame();
  advance(options.start_settle);

  auto fail = [&](const std::string& kind, int step, const std::string& member,
                  const std::string& reason) {
    result.failure_kind = kind;
    result.failed_step = step;
    result.failure_member = member;
    result.reason = reason;
  };

  Eigen::Vector3d last_grasp =
      world.GraspPose(world.WeldActive(1) ? 1 : 2).translation();
  for (size_t k = 0; k < steps.size() && result.failure_kind.empty(); ++k) {
    ExecutionStep step = steps[k];
    const int number = static_cast<int>(k) + 1;
    StepRecord record;
    // closed loop: the step re-planned from where the robot really is (both
    // grippers still holding, at rest)
    if (options.before_step) {
      const auto t0 = std::chrono::steady_clock::now();
      record.replan = options.before_step(k, world, &step);
      result.replan_seconds +=
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
              .count();
    }
    record.swing = step.swing;
    const double t_step = world.time();
    if (world.WeldActive(step.swing)) world.Release(step.swing);

    // every physics step: contacts, joint limits, tracking error
    auto monitor = [&](const models::JointVector& q_ref) {
      frame();
      const models::JointVector q = world.JointPositions();
      const double err = (q - q_ref).cwiseAbs().maxCoeff();
      record.max_tracking_error = std::max(record.max_tracking_error, err);
      if (err > options.max_tracking_error) {
        int j = 0;
        (q - q_ref).cwiseAbs().maxCoeff(&j);
        fail("tracking error", number, "",
             fmt::format("tracking error at step {}: {} is {:.3f} rad from its "
                         "reference (limit {:.3f})",
                         number, params.joint_names[j], err,
                         options.max_tracking_error));
        return false;
      }
      for (int j = 0; j < 5; ++j) {
        const models::JointLimit& lim = params.limits[j];
        if (lim.limited && (q[j] < lim.lower - options.joint_limit_margin ||
                            q[j] > lim.upper + options.joint_limit_margin)) {
          fail("joint limit", number, "",
               fmt::format("joint limit at step {}: {} = {:.3f} rad outside "
                           "[{:.2f}, {:.2f}]",
                           number, params.joint_names[j], q[j], lim.lower,
                           lim.upper));
          return false;
        }
      }
      const Eigen::Vector3d p_swing = world.GraspPose(step.swing).translation();
      for (const RobotContact& c : world.RobotTrussContacts()) {
        if (c.gripper == step.swing && c.is_member) {
          // grasping or releasing: the centre is at that member's axis
          const auto index = truth.FindMember(c.truss_object);
          if (index && models::DistanceToAxis(p_swing, truth.members[*index]) <=
                           options.contact_zone) {
            ++record.touches;
            continue;
          }
        }
        if (c.penetration <= options.collision_depth) {
          ++record.touches;
          continue;
        }
        const std::string what = c.is_member ? c.truss_object
                                 : c.truss_object == kGroundName
                                     ? std::string("the ground")
                                     : "linker " + c.truss_object;
        fail("collision", number, c.is_member ? c.truss_object : "",
             fmt::format(
                 "collision with {} during step {} ({}, {:.1f} mm deep)", what,
                 number, c.robot_geom, Millimetres(c.penetration)));
        return false;
      }
      return true;
    };
    TrackingOptions tracking;
    tracking.settle_time = options.settle_time;
    const TrackingSummary followed =
        FollowTrajectory(world, step.trajectory, tracking, monitor);
    record.simulated_seconds = world.time() - t_step;
    result.max_tracking_error =
        std::max(result.max_tracking_error, record.max_tracking_error);
    if (followed.stopped) {
      result.steps.push_back(record);
      break;
    }

    // close the swing gripper only on a true member within tolerance
    const Eigen::Isometry3d X_WS = world.GraspPose(step.swing);
    const CaptureCheck capture =
        CheckCapture(truth, X_WS, params, options.capture);
    record.radial_offset = capture.radial;
    record.angle_offset = capture.angle;
    record.s = capture.s;
    if (!capture.captured) {
      const std::string member =
          capture.member >= 0
              ? truth.members[static_cast<size_t>(capture.member)].id
              : "";
      fail("missed grasp", number, member,
           fmt::format("missed grasp at step {} on member {}: {}", number,
                       member.empty() ? "(none)" : member, capture.why));
      result.steps.push_back(record);
      break;
    }
    record.member = truth.members[static_cast<size_t>(capture.member)].id;
    result.max_radial_offset =
        std::max(result.max_radial_offset, capture.radial);
    const models::Member& held =
        truth.members[static_cast<size_t>(capture.member)];
    world.Grasp(step.swing, record.member,
                options.self_centring ? std::optional<Eigen::Isometry3d>(
                                            models::CentreOnAxis(held, X_WS))
                                      : std::nullopt);
    advance(options.grasp_time);
    last_grasp = X_WS.translation();
    record.simulated_seconds = world.time() - t_step;
    result.steps.push_back(record);
  }

  // a grasp is only known to the capture tolerance: the planner put it
  // within goal_tolerance on its model, the jaws within capture.radial
  result.goal_distance = (last_grasp - goal).norm();
  const double tolerance = goal_tolerance + options.capture.radial;
  if (result.failure_kind.empty()) {
    if (result.goal_distance > tolerance) {
      fail("goal not reached", -1, "",
           fmt::format("goal not reached: the last grasp is {:.3f} m from the "
                       "goal (tolerance {:.3f} m + {:.3f} m capture)",
                       result.goal_distance, goal_tolerance,
                       options.capture.radial));
    } else {
      result.success = true;
    }
  }
  result.simulated_seconds = world.time() - t_start;
  result.wall_seconds = std::chrono::duration<double>(
                            std::chrono::steady_clock::now() - wall_start)
                            .count();
  return result;
}

}  // namespace climb::sim
