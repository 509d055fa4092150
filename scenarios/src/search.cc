#include "search.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <random>

#include "look.h"
#include "planner/kinematics.h"
#include "planner/motion.h"
#include "sensors/renderer.h"
#include "sensors/scan.h"
#include "sim/scene.h"
#include "tem/modelling.h"

namespace climb::scenarios::internal {
namespace {

// joint vectors sampled for the views: at ~1 µs of kinematics each, a
// thousand cover the 5-D joint space coarsely in a millisecond
constexpr int kViewSamples = 4000;
// a view must show space the model does not explain: at least this fraction
// of its rays meets no modelled member
constexpr double kMinUnknown = 0.5;
// two views look at foci at least this far apart (m)
constexpr double kViewSpacing = 0.15;
// the camera and its focus stay this far above the ground (m)
constexpr double kGroundClearance = 0.05;
// looks taken at most
constexpr int kMaxLooks = 4;

double Uniform(std::mt19937_64& rng, double lo, double hi) {
  // from the top 53 bits: the same numbers with every standard library
  const double u = static_cast<double>(rng() >> 11) * 0x1.0p-53;
  return lo + (hi - lo) * u;
}

// the fraction of a 5×5 grid of rays over the camera's image at X_WO, each
// to the far range, that meets no modelled member
double UnknownFraction(const models::Truss& model,
                       const sensors::HandCamera& camera,
                       const Eigen::Isometry3d& X_WO) {
  const models::CameraIntrinsics K = sensors::Intrinsics(camera.camera);
  const Eigen::Vector3d o = X_WO.translation();
  int free = 0;
  for (int i = 0; i < 5; ++i) {
    for (int j = 0; j < 5; ++j) {
      const double u = (0.1 + 0.2 * i) * camera.camera.width;
      const double v = (0.1 + 0.2 * j) * camera.camera.height;
      const Eigen::Vector3d ray((u - K.cx) / K.fx, (v - K.cy) / K.fy, 1.0);
      const Eigen::Vector3d end =
          X_WO * (ray.normalized() * camera.camera.max_range);
      bool hit = false;
      for (const models::Member& m : model.members) {
        if (models::SegmentDistance(o, end, m.a, m.b) <= m.radius) {
          hit = true;
          break;
        }
      }
      free += !hit;
    }
  }
  return free / 25.0;
}

// drives the robot along `path` in the true scene until a truss contact
// other than the holder's own grasp: "" or what it touched
std::string Drive(sim::World& world, int holder,
                  const sim::JointTrajectory& path) {
  std::string touched;
  const std::optional<std::string> held = world.HeldMember(holder);
  sim::TrackingOptions tracking;
  tracking.settle_time = 0.3;
  sim::FollowTrajectory(world, path, tracking, [&](const models::JointVector&) {
    for (const sim::RobotContact& c : world.RobotTrussContacts()) {
      if (c.gripper == holder && held && c.truss_object == *held) continue;
      touched = c.robot_geom + " touched " + c.truss_object;
      return false;
    }
    return true;
  });
  return touched;
}

// drives the robot along `there` in the true scene, takes the camera's
// frames unless it touched something, and drives back the way it came
// (which the robot has driven); the frames' points onto *seen
void DriveAndLook(sim::World& world, sensors::Renderer& renderer,
                  const models::Truss& truth, int holder,
                  const sim::JointTrajectory& there,
                  const sensors::HandCamera& camera, std::uint64_t seed,
                  SearchLookRecord* r, std::vector<Eigen::Vector3f>* seen) {
  r->note = Drive(world, holder, there);
  if (r->note.empty()) {
    const Eigen::Isometry3d X_WO =
        world.GraspPose(3 - holder) * MountPose(camera.mount);
    const tem::WeightedPoints look =
        TakeFrames(world, renderer, truth, camera, X_WO, seed);
    r->frames = camera.frames;
    r->points = look.points.size();
    seen->insert(seen->end(), look.points.begin(), look.points.end());
  }
  const std::string back = Drive(world, holder, Reversed(there));
  if (!back.empty()) r->note += (r->note.empty() ? "" : "; ") + back;
}

}  // namespace

sim::JointTrajectory Reversed(const sim::JointTrajectory& forward) {
  sim::JointTrajectory back;
  const double end = forward.t.back();
  for (size_t k = forward.t.size(); k-- > 0;) {
    back.t.push_back(end - forward.t[k]);
    back.q.push_back(forward.q[k]);
  }
  return back;
}

Eigen::Isometry3d BelievedStartPose(const models::Truss& model,
                                    const models::RobotPlacement& start,
                                    const models::ClimbotParams& params) {
  const Eigen::Isometry3d X_WG1 = sim::PlacementPose(model, start, params);
  return start.gripper == 1 ? X_WG1
                            : planner::SwingPose(params, 1, X_WG1,
                                                 models::JointVector::Zero());
}

std::vector<SearchView> SearchViews(const models::ClimbotParams& params,
                                    int holder, const Eigen::Isometry3d& X_WH,
                                    const models::Truss& model,
                                    const sensors::HandCamera& camera,
                                    const Eigen::Vector3d& goal, int count,
                                    std::uint64_t seed,
                                    const ViewValid& valid) {
  const double focus_range =
      0.5 * (camera.camera.min_range + camera.camera.max_range);
  const double floor = model.ground_height + kGroundClearance;
  std::mt19937_64 rng(seed);
  std::vector<std::pair<double, SearchView>> scored;
  for (int k = 0; k < kViewSamples; ++k) {
    SearchView v;
    for (int j = 0; j < 5; ++j) {
      const models::JointLimit& l = params.limits[j];
      v.q[j] = l.limited ? Uniform(rng, l.lower, l.upper)
                         : Uniform(rng, -M_PI, M_PI);
    }
    const Eigen::Isometry3d X_WO =
        planner::SwingPose(params, holder, X_WH, v.q) * MountPose(camera.mount);
    v.focus = X_WO * Eigen::Vector3d(0, 0, focus_range);
    if (X_WO.translation().z() < floor || v.focus.z() < floor) continue;
    scored.emplace_back((v.focus - goal).norm(), v);
  }
  std::stable_sort(
      scored.begin(), scored.end(),
      [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<SearchView> views;
  for (const auto& [distance, v] : scored) {
    if (static_cast<int>(views.size()) >= count) break;
    bool near = false;
    for (const SearchView& w : views)
      near = near || (w.focus - v.focus).norm() < kViewSpacing;
    if (near) continue;
    const Eigen::Isometry3d X_WO =
        planner::SwingPose(params, holder, X_WH, v.q) * MountPose(camera.mount);
    if (UnknownFraction(model, camera, X_WO) < kMinUnknown) continue;
    if (!valid(v.q)) continue;
    views.push_back(v);
  }
  return views;
}

std::vector<SearchLookRecord> LookForMissing(
    sim::World& world, const models::Truss& truth, models::Truss* model,
    const models::RobotPlacement& start, const Eigen::Vector3d& goal,
    const models::ClimbotParams& params, const planner::PlannerOptions& plan,
    const LookOptions& options, const std::function<bool()>& replan) {
  const int holder = start.gripper;
  const Eigen::Isometry3d X_WH = BelievedStartPose(*model, start, params);
  // free motions: nothing held by the swing gripper, nothing to approach
  planner::MotionOptions motion_options = plan.motion;
  motion_options.approach_distance = 0;
  motion_options.retreat_distance = 0;
  sensors::Renderer renderer(world);
  // the servos carry the arm's weight, as they do when the climb runs
  world.SetGravityCompensation(true);
  planner::StepRequest request;
  request.base = holder;
  request.X_WB = X_WH;
  request.base_member = start.member;
  request.q_start = world.JointPositions();
  auto motion =
      std::make_unique<planner::MotionPlanner>(*model, params, motion_options);
  const std::vector<SearchView> views = SearchViews(
      params, holder, X_WH, *model, options.camera, goal, kMaxLooks,
      options.seed ^ 0x5EA2C4ull,
      [&](const models::JointVector& q) { return motion->Valid(request, q); });
  // every look's points, modelled afresh after each look against the model
  // as it was: a member seen in several views grows with each
  const models::Truss before = *model;
  std::vector<Eigen::Vector3f> seen;
  std::vector<SearchLookRecord> records;
  for (size_t k = 0; k < views.size(); ++k) {
    const auto t0 = std::chrono::steady_clock::now();
    SearchLookRecord r;
    r.view = static_cast<int>(k) + 1;
    r.q = views[k].q;
    request.q_goal = views[k].q;
    const planner::StepMotion m =
        motion->Plan(request, static_cast<std::uint32_t>(options.seed + k));
    if (!m.found) {
      r.note = "no motion there on the model: " + m.failure;
    } else {
      DriveAndLook(world, renderer, truth, holder, {m.t, m.q}, options.camera,
                   options.seed * 0x9E3779B97F4A7C15ull + 1000 + k, &r, &seen);
    }
    if (r.points > 0) {
      *model = before;
      for (const models::Member& added : tem::FindUnmodelledMembers(
               seen, before, kOtherMargin, options.view, options.tem)) {
        model->members.push_back(added);
        r.added.push_back(added.id);
      }
      motion = std::make_unique<planner::MotionPlanner>(*model, params,
                                                        motion_options);
    }
    r.seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
            .count();
    records.push_back(r);
    if (!records.back().added.empty() && replan()) break;
  }
  return records;
}

}  // namespace climb::scenarios::internal
