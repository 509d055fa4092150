#include "scenarios/climb.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <utility>

#include "look.h"
#include "planner/kinematics.h"
#include "search.h"
#include "sim/world.h"

namespace climb::scenarios {

namespace {

// The largest change of a step's goal joints that re-planning accepts
// (rad): the corrections are ~0.02 rad; a flipped grasp differs by π.
constexpr double kMaxReplanChange = 0.25;
// The same after a look: a target the look moved by up to its 40 mm band
// changes the wrist joints by up to ~0.3 rad at the robot's reach
constexpr double kMaxLookChange = 0.6;
// How far a look may move the target: LookOptions::band's default (m)
constexpr double kLookBand = 0.04;
// Where on the corrected target re-planning after a look tries, from the
// planned s (m): a grasp the correction moved may have come too close to
// the other gripper or a linker; the planner's candidates are ~0.1 m apart
const std::vector<double> kLookShifts{0.0, 0.03, -0.03, 0.06, -0.06};
// How far from its target's modelled axis a planned motion may end and
// still run when re-planning fails (m): the capture tolerance's radial
// 10 mm, beyond which the gripper would miss
constexpr double kMaxMismatch = 0.010;
// Look steps toward the goal after a climb that went only as far as the
// model reached (StepReplanner::LookFurther): as many as the looks from the
// start
constexpr int kMaxFurtherLooks = 4;
// Such a climb goes only where it gets this much nearer the goal than the
// start grasp (m): less is no way forward, about one step
constexpr double kMinAdvance = 0.3;
// How far the measured joints may lie from a planned motion's start for it
// to run (rad): sim::ExecutionOptions::max_tracking_error's default, which
// a larger jump exceeds at once
constexpr double kMaxStartJump = 0.1;

// The trajectory moved by whole turns of its I joints to start nearest q.
void ShiftTurns(const models::ClimbotParams& params,
                const models::JointVector& q, sim::JointTrajectory* t) {
  if (t->q.empty()) return;
  const models::JointVector shift =
      planner::NearestTurn(params, t->q.front(), q) - t->q.front();
  for (models::JointVector& w : t->q) w += shift;
}

// OMPL's seed for re-planning step `index`, one stream per kind of re-plan
std::uint32_t Seed(std::uint64_t seed, std::uint64_t stride, size_t index) {
  return static_cast<std::uint32_t>(seed + stride * (index + 1));
}

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since)
      .count();
}

}  // namespace

StartMatch MatchStart(const models::Truss& truth,
                      const models::RobotPlacement& start,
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
    const double d = models::DistanceToAxis(p, m);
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

namespace {

// the robot–linker contacts in `world` (a scene of a model) as it is now
std::vector<sim::RobotContact> LinkerContacts(sim::World& world) {
  world.UpdateCollisions();
  std::vector<sim::RobotContact> contacts;
  for (const sim::RobotContact& c : world.RobotTrussContacts()) {
    if (!c.is_member && c.truss_object != sim::kGroundName)
      contacts.push_back(c);
  }
  return contacts;
}

// a scene of `model` for collision queries, the robot at `placement`
sim::World ModelScene(const models::Truss& model,
                      const models::RobotPlacement& placement,
                      const models::ClimbotParams& params) {
  sim::SceneOptions options;
  options.robot = params;
  options.offscreen_width = 64;
  options.offscreen_height = 64;
  options.validate_truss = false;  // a model may overlap itself
  return sim::World(sim::BuildScene(model, placement, options), "the model");
}

// Shrinks the linkers of *model that `contacts` (the robot's contacts with
// the model's linkers) finds until it finds none, removing those below
// 5 mm; appends their ids to *clipped. A few rounds, as shrinking one linker
// may leave another's contact the deepest.
void ShrinkLinkers(
    const std::function<std::vector<sim::RobotContact>(const models::Truss&)>&
        contacts,
    models::Truss* model, std::vector<std::string>* clipped) {
  // clear of the robot by 2 mm
  constexpr double kClearance = 0.002, kMinSize = 0.005;
  for (int round = 0; round < 8; ++round) {
    const std::vector<sim::RobotContact> found = contacts(*model);
    if (found.empty()) break;
    for (const sim::RobotContact& c : found) {
      auto it = std::find_if(
          model->linkers.begin(), model->linkers.end(),
          [&](const models::Linker& l) { return l.id == c.truss_object; });
      if (it == model->linkers.end()) continue;  // removed this round
      const double by = c.penetration + kClearance;
      const bool sphere = it->shape == models::LinkerShape::kSphere;
      if (sphere) {
        it->size.x() -= by;
      } else {
        it->size.array() -= by;
      }
      if (std::find(clipped->begin(), clipped->end(), it->id) == clipped->end())
        clipped->push_back(it->id);
      if ((sphere ? it->size.x() : it->size.minCoeff()) < kMinSize)
        model->linkers.erase(it);
    }
  }
}

}  // namespace

std::vector<std::string> ClipLinkersAtStart(const models::Truss& truth,
                                            const models::RobotPlacement& start,
                                            const models::ClimbotParams& params,
                                            models::Truss* model) {
  std::vector<std::string> clipped;
  ShrinkLinkers(
      [&](const models::Truss& m) -> std::vector<sim::RobotContact> {
        const StartMatch match = MatchStart(truth, start, m);
        if (!match.found) return {};
        sim::World world = ModelScene(match.model, match.placement, params);
        world.IgnoreContacts(match.placement.gripper, match.placement.member);
        return LinkerContacts(world);
      },
      model, &clipped);
  return clipped;
}

std::vector<std::string> ClipLinkersAt(const Eigen::Isometry3d& X_WG1,
                                       const models::JointVector& q,
                                       const models::ClimbotParams& params,
                                       models::Truss* model) {
  std::vector<std::string> clipped;
  if (model->members.empty() || model->linkers.empty()) return clipped;
  ShrinkLinkers(
      [&](const models::Truss& m) {
        // placed anywhere, then moved where the robot is
        sim::World world =
            ModelScene(m, {m.members.front().id, 0, 0, 1}, params);
        world.SetRootPose(X_WG1);
        world.SetJointPositions(q);
        return LinkerContacts(world);
      },
      model, &clipped);
  return clipped;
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
    step.approach_start = p.approach_start;
    steps.push_back(std::move(step));
  }
  return steps;
}

struct StepReplanner::Impl {
  Impl(const models::Truss& m, const planner::PlanResult& p,
       const models::ClimbotParams& prm, const planner::PlannerOptions& o)
      : model(m),
        steps(p.steps),
        params(prm),
        options(o),
        motion(std::make_unique<planner::MotionPlanner>(
            m, prm, WithTurnMargin(o.motion))) {}

  // the measured I joints may lie just beyond ±π
  static planner::MotionOptions WithTurnMargin(planner::MotionOptions o) {
    o.turn_margin = M_PI / 2;
    return o;
  }

  const models::Truss& model;
  // what each step means to do: the plan's steps, from where a rest plan
  // replaced them that plan's
  std::vector<planner::PlanStep> steps;
  models::ClimbotParams params;
  planner::PlannerOptions options;
  std::unique_ptr<planner::MotionPlanner> motion;  // on `model`
  // the same for approaches re-planned after a look (made when first
  // needed): the swing gripper rests at the approach's start, up to
  // approach_distance + kLookBand from the corrected grasp, its open fingers
  // already about the target; touching the target there is part of
  // grasping it (the executor allows it within 0.12 m of the axis)
  std::unique_ptr<planner::MotionPlanner> approach_motion;
  planner::MotionPlanner& ApproachMotion() {
    if (!approach_motion) {
      planner::MotionOptions o = WithTurnMargin(options.motion);
      o.contact_zone = o.approach_distance + kLookBand;
      approach_motion =
          std::make_unique<planner::MotionPlanner>(model, params, o);
    }
    return *approach_motion;
  }
  // what the robot believes of each gripper's grasp pose, and the modelled
  // member it holds ("" while open)
  std::array<Eigen::Isometry3d, 2> X_W{Eigen::Isometry3d::Identity(),
                                       Eigen::Isometry3d::Identity()};
  std::array<std::string, 2> holds;
  // the step under way: the gripper that holds, its belief, its member
  int holder{1};
  Eigen::Isometry3d X_WH{Eigen::Isometry3d::Identity()};
  std::string held;
  bool corrected{false};  // the model changed since the plan (ModelChanged)
  // why the rest may now go another way (ModelChanged), "" for no reason
  std::string plan_rest_why;
  // PlanRestTo's goal and tolerance, and what the rest plans did
  std::optional<std::pair<Eigen::Vector3d, double>> rest_goal;
  std::vector<RestPlanRecord> rest_plans;
  WeldHook on_weld;  // OnWeld's, or empty
  // LookFurther's camera and the look steps left; which steps are look steps
  std::optional<sensors::HandCamera> further_camera;
  int looks_left{0};
  std::vector<char> look_step;
  std::vector<Eigen::Vector3d> looked_at;  // the look steps' foci
  std::string further_said;                // what the last Further did
  // free motions to a view: leaving the held member, approaching none
  std::unique_ptr<planner::MotionPlanner> view_motion;
  planner::MotionPlanner& ViewMotion() {
    if (!view_motion) {
      planner::MotionOptions o = WithTurnMargin(options.motion);
      o.approach_distance = 0;
      view_motion = std::make_unique<planner::MotionPlanner>(model, params, o);
    }
    return *view_motion;
  }

  void Track(size_t index, const models::JointVector& q);
  std::string Further(size_t index, const models::JointVector& q,
                      std::vector<sim::ExecutionStep>* out);
  std::string LookStep(size_t index, const models::JointVector& q,
                       sim::ExecutionStep* out);
  void Rename(const std::vector<std::string>& merged, const std::string& into);
  bool HoldFor(size_t index);
  bool PlanRest(size_t index, const models::JointVector& q,
                const std::string& why, std::vector<sim::ExecutionStep>* out,
                std::string* said);

  // a re-planned motion, how far its goal moved from the planned one and
  // how much its goal joints changed
  struct Motion {
    planner::StepMotion step;
    double moved{0};   // m
    double change{0};  // rad
  };
  std::string TryPlan(size_t index, const models::JointVector& q,
                      const std::string& from_member, double s,
                      std::uint32_t seed, double max_change,
                      planner::MotionPlanner* planner, Motion* motion);
  std::string PlanTo(size_t index, const models::JointVector& q,
                     const std::string& from_member, std::uint32_t seed,
                     double max_change, const std::vector<double>& shifts,
                     planner::MotionPlanner* planner, sim::ExecutionStep* step);
  double Mismatch(size_t index, const models::JointVector& q) const;
};

StepReplanner::StepReplanner(const models::Truss& model,
                             const models::RobotPlacement& start,
                             const planner::PlanResult& plan,
                             const models::ClimbotParams& params,
                             const planner::PlannerOptions& options)
    : impl_(std::make_unique<Impl>(model, plan, params, options)) {
  // the start as the planner saw it: the robot straight on its grasp
  impl_->X_W[start.gripper - 1] =
      internal::BelievedStartPose(model, start, params);
  impl_->holds[start.gripper - 1] = start.member;
}

StepReplanner::~StepReplanner() = default;

void StepReplanner::PlanRestTo(const Eigen::Vector3d& goal, double tolerance) {
  impl_->rest_goal.emplace(goal, tolerance);
}

std::string StepReplanner::operator()(size_t index, const sim::World& world,
                                      std::vector<sim::ExecutionStep>* steps) {
  Impl& r = *impl_;
  const models::JointVector q = world.JointPositions();
  // after the last step: what the last grasp told, and maybe further looks
  if (index == r.steps.size() && steps->empty()) {
    r.Track(index, q);
    r.further_said = r.Further(index, q, steps);
    return r.further_said;
  }
  if (index >= r.steps.size() || steps->empty())
    return "kept: not a step of the plan";
  r.Track(index, q);
  // the planned step in the turns of the robot's I joints, for when it runs
  // unchanged
  ShiftTurns(r.params, q, &steps->front().trajectory);
  const bool may_plan_rest = r.rest_goal && index > 0;
  std::string said;
  // the model changed so that the rest may go another way: planned afresh
  const std::string why = r.plan_rest_why;  // PlanRest clears it
  if (may_plan_rest && !why.empty() && r.PlanRest(index, q, why, steps, &said))
    return said;
  if (!r.HoldFor(index)) return "kept: the plan's grippers differ";
  const std::string from = r.holds[r.steps[index].swing - 1];
  // once a look has corrected the model, the robot may hold where the plan
  // never meant it to: re-planning allows what it allows after a look
  sim::ExecutionStep* step = &steps->front();
  const std::string kept =
      r.corrected ? r.PlanTo(index, q, from, Seed(r.options.seed, 7919, index),
                             kMaxLookChange, kLookShifts, r.motion.get(), step)
                  : r.PlanTo(index, q, from, Seed(r.options.seed, 7919, index),
                             kMaxReplanChange, {0.0}, r.motion.get(), step);
  if (step->stop.empty() || !may_plan_rest) return kept;
  // the step cannot run as planned: the rest of the climb from here
  const std::string stop = step->stop;
  if (r.PlanRest(index, q,
                 "step " + std::to_string(index + 1) + " could not run", steps,
                 &said))
    return kept + "; " + said;
  steps->front().stop = stop + "; " + said;
  return kept;
}

std::string StepReplanner::ReplanApproach(size_t index, const sim::World& world,
                                          sim::ExecutionStep* rest) {
  Impl& r = *impl_;
  if (index >= r.steps.size()) return "kept: not a step of the plan";
  const models::JointVector q = world.JointPositions();
  ShiftTurns(r.params, q, &rest->trajectory);
  // the swing gripper holds nothing: no retreat, a free motion (from the
  // approach's start, a short one) and the approach
  return r.PlanTo(index, q, "", Seed(r.options.seed, 104729, index),
                  kMaxLookChange, kLookShifts, &r.ApproachMotion(), rest);
}

void StepReplanner::OnWeld(WeldHook hook) { impl_->on_weld = std::move(hook); }

void StepReplanner::LookFurther(const sensors::HandCamera& camera,
                                int max_looks) {
  impl_->further_camera = camera;
  impl_->looks_left = max_looks;
}

const std::string& StepReplanner::after_last() const {
  return impl_->further_said;
}

bool StepReplanner::IsLookStep(size_t index) const {
  const std::vector<char>& l = impl_->look_step;
  return index < l.size() && l[index];
}

void StepReplanner::ModelChanged(const std::string& plan_rest) {
  Impl& r = *impl_;
  r.motion = std::make_unique<planner::MotionPlanner>(
      r.model, r.params, Impl::WithTurnMargin(r.options.motion));
  r.approach_motion.reset();
  r.view_motion.reset();
  r.corrected = true;
  if (r.plan_rest_why.empty()) r.plan_rest_why = plan_rest;
}

Eigen::Isometry3d StepReplanner::BelievedGripper1(
    const models::JointVector& q) const {
  const Impl& r = *impl_;
  return r.holder == 1 ? r.X_WH : planner::SwingPose(r.params, 2, r.X_WH, q);
}

const planner::PlanStep* StepReplanner::Planned(size_t index) const {
  return index < impl_->steps.size() ? &impl_->steps[index] : nullptr;
}

const std::vector<RestPlanRecord>& StepReplanner::rest_plans() const {
  return impl_->rest_plans;
}

// before step `index`: the gripper that closed at the end of the last step
// believed where the joints put it, told to the weld hook, then centred on
// the modelled axis of the member it closed on (as the jaws centre the pole)
void StepReplanner::Impl::Track(size_t index, const models::JointVector& q) {
  if (index == 0) return;
  const planner::PlanStep& last = steps[index - 1];
  const int stayed = 3 - last.swing;
  const Eigen::Isometry3d X_raw =
      planner::SwingPose(params, stayed, X_W[stayed - 1], q);
  std::string member = last.target.member;
  if (on_weld) {
    ClosedGrasp grasp;
    grasp.step = index - 1;
    grasp.gripper = last.swing;
    grasp.X_WG = X_raw;
    grasp.planned = member;
    grasp.X_WG1 = last.swing == 1 ? X_raw : X_W[0];
    grasp.q = q;
    const WeldFact fact = on_weld(grasp);
    Rename(fact.merged, fact.member);
    member = fact.member;
  }
  X_W[last.swing - 1] = models::CentreOnAxis(model.MemberById(member), X_raw);
  holds[last.swing - 1] = member;
}

// after the last step (`index`, > 0): unless the gripper that closed last
// is at the goal, the rest planned afresh when a look asked for it, else a
// look step into *out while any are left
std::string StepReplanner::Impl::Further(size_t index,
                                         const models::JointVector& q,
                                         std::vector<sim::ExecutionStep>* out) {
  if (!rest_goal || !further_camera || index == 0) return "kept: done";
  const int closed = steps[index - 1].swing;
  const double d = (X_W[closed - 1].translation() - rest_goal->first).norm();
  if (d <= rest_goal->second) return "kept: at the goal";
  std::string said;
  const std::string why = plan_rest_why;  // PlanRest clears it
  if (!why.empty() && PlanRest(index, q, why, out, &said)) return said;
  if (!said.empty()) said += "; ";
  if (looks_left <= 0)
    return said + fmt::format("{:.2f} m from the goal, no look left", d);
  --looks_left;
  sim::ExecutionStep step;
  const std::string failed = LookStep(index, q, &step);
  if (!failed.empty()) return said + failed;
  out->push_back(std::move(step));
  return said + fmt::format("{:.2f} m from the goal: a look toward it", d);
}

// a look step after step `index` - 1: the gripper that closed then swings
// out to a view toward the goal and back the way it went; "" with *out, or
// why there is none
std::string StepReplanner::Impl::LookStep(size_t index,
                                          const models::JointVector& q,
                                          sim::ExecutionStep* out) {
  const int swing = steps[index - 1].swing, holder = 3 - swing;
  planner::StepRequest request;
  request.base = holder;
  request.X_WB = X_W[holder - 1];
  request.base_member = holds[holder - 1];
  request.from_member = holds[swing - 1];
  request.q_start = q;
  planner::MotionPlanner& motion = ViewMotion();
  const std::vector<internal::SearchView> views = internal::SearchViews(
      params, holder, request.X_WB, model, *further_camera, rest_goal->first, 4,
      Seed(options.seed, 6700417, index),
      [&](const models::JointVector& v) { return motion.Valid(request, v); });
  std::string first_failure;
  for (size_t k = 0; k < views.size(); ++k) {
    const internal::SearchView& view = views[k];
    // another view than the looks before (SearchViews's spacing)
    if (std::any_of(looked_at.begin(), looked_at.end(),
                    [&](const Eigen::Vector3d& f) {
                      return (f - view.focus).norm() < 0.15;
                    }))
      continue;
    request.q_goal = view.q;
    const planner::StepMotion there =
        motion.Plan(request, Seed(options.seed, 1299709, index) + k);
    if (!there.found) {
      if (first_failure.empty()) first_failure = there.failure;
      continue;
    }
    const sim::JointTrajectory back = internal::Reversed({there.t, there.q});
    planner::PlanStep p;
    p.swing = swing;
    p.base = {holder, holds[holder - 1], 0, 0};
    p.target = {swing, holds[swing - 1], 0, 0};
    p.t = there.t;
    p.q = there.q;
    for (size_t k = 1; k < back.q.size(); ++k) {
      p.t.push_back(there.t.back() + back.t[k]);
      p.q.push_back(back.q[k]);
    }
    p.approach_start = static_cast<int>(there.q.size()) - 1;
    looked_at.push_back(view.focus);
    steps.push_back(p);
    look_step.resize(steps.size(), 0);
    look_step.back() = 1;
    out->swing = swing;
    out->trajectory = {p.t, p.q};
    out->approach_start = p.approach_start;
    out->planned_target =
        "a look toward the goal, back onto " + p.target.member;
    return "";
  }
  if (views.empty()) return "no view toward the goal is free on the model";
  return fmt::format(
      "no motion to any of {} views toward the goal on the model{}",
      views.size(),
      first_failure.empty() ? std::string(" (all looked at before)")
                            : " (first: " + first_failure + ")");
}

// members `merged` are now member `into`: in the steps and what is held
void StepReplanner::Impl::Rename(const std::vector<std::string>& merged,
                                 const std::string& into) {
  auto rename = [&](std::string* id) {
    if (std::find(merged.begin(), merged.end(), *id) != merged.end())
      *id = into;
  };
  for (planner::PlanStep& p : steps) {
    rename(&p.base.member);
    rename(&p.target.member);
  }
  for (std::string& h : holds) rename(&h);
}

// the holder of step `index`, its belief and member; false when the
// gripper that would hold holds nothing
bool StepReplanner::Impl::HoldFor(size_t index) {
  holder = 3 - steps[index].swing;
  X_WH = X_W[holder - 1];
  held = holds[holder - 1];
  return !held.empty();
}

// plans the climb afresh on the model from where both grippers hold before
// step `index` (> 0), the joints q; records it. When found, its steps
// replace those from `index` on, here and in *out, and HoldFor holds for
// the first. *said tells what it did.
bool StepReplanner::Impl::PlanRest(size_t index, const models::JointVector& q,
                                   const std::string& why,
                                   std::vector<sim::ExecutionStep>* out,
                                   std::string* said) {
  const auto t0 = std::chrono::steady_clock::now();
  planner::HeldStart start;
  start.base = 3 - steps[index - 1].swing;  // the gripper that stayed
  start.X_WB = X_W[start.base - 1];
  start.q = q;
  start.members = holds;
  planner::PlannerOptions o = options;
  o.seed = Seed(options.seed, 15485863, index);
  planner::PlanResult plan;
  try {
    plan = planner::PlanClimbFrom(model, start, rest_goal->first,
                                  rest_goal->second, params, o);
  } catch (const std::invalid_argument& e) {
    plan.reason = e.what();
  }
  plan_rest_why.clear();
  RestPlanRecord record;
  record.step = static_cast<int>(index) + 1;
  record.why = why;
  record.found = plan.found;
  record.reason = plan.reason;
  for (const planner::Grasp& g : plan.grasps)
    record.grasps.push_back(fmt::format("{}@{:.3f}", g.member, g.s));
  record.steps = static_cast<int>(plan.steps.size());
  record.ompl_calls = plan.statistics.ompl_calls;
  record.validity_checks = plan.statistics.validity_checks;
  record.seconds = Seconds(t0);
  rest_plans.push_back(record);
  if (!plan.found) {
    *said = "planning the rest failed: " + plan.reason;
    return false;
  }
  steps.resize(index);
  steps.insert(steps.end(), plan.steps.begin(), plan.steps.end());
  look_step.resize(std::min(look_step.size(), index));
  *out = ExecutionSteps(plan);
  if (!out->empty()) {
    ShiftTurns(params, q, &out->front().trajectory);
    HoldFor(index);
  }
  *said = fmt::format("planned the rest afresh ({}): {} steps", why,
                      plan.steps.size());
  return true;
}

// IK from the holder's believed pose to step `index`'s planned target on
// the model at `s` (the solution nearest the planned one) and a motion to
// it from the measured joints q, with the swing gripper leaving
// `from_member` ("": holding nothing). "" with *motion on success, else
// why not.
std::string StepReplanner::Impl::TryPlan(
    size_t index, const models::JointVector& q, const std::string& from_member,
    double s, std::uint32_t seed, double max_change,
    planner::MotionPlanner* planner, Motion* motion) {
  Impl& r = *this;
  const planner::PlanStep& p = r.steps[index];
  const models::Member& target = r.model.MemberById(p.target.member);
  const std::vector<planner::GraspIkSolution> sols =
      planner::GraspInverseKinematics(r.params, r.holder, r.X_WH, target, s,
                                      r.options.grasps.angle_step);
  const planner::GraspIkSolution* best = nullptr;
  auto change_of = [&](const planner::GraspIkSolution& sol) {
    return (planner::NearestTurn(r.params, sol.q, p.q.back()) - p.q.back())
        .norm();
  };
  for (const planner::GraspIkSolution& sol : sols) {
    if (!best || change_of(sol) < change_of(*best)) best = &sol;
  }
  if (!best) return "no IK solution from the measured grasp";
  // another branch or the jaws turned round is another motion, not a
  // correction of this one
  motion->change = change_of(*best);
  if (motion->change > max_change) {
    return fmt::format(
        "the nearest IK solution is {:.2f} rad from the "
        "planned one",
        motion->change);
  }
  planner::StepRequest request;
  request.base = r.holder;
  request.X_WB = r.X_WH;
  request.base_member = r.held;
  request.from_member = from_member;
  request.target_member = p.target.member;
  // planned in the planner's joint space, (−π, π] widened by its turn
  // margin for the I joints: the goal the turn nearest the start, then both
  // moved by whole turns so that their midpoint lies in (−π, π] (with the
  // start wrapped instead, a goal up to π further on could leave the space)
  models::JointVector q_start = q;
  models::JointVector q_goal = planner::NearestTurn(r.params, best->q, q);
  for (int j = 0; j < 5; ++j) {
    if (r.params.limits[j].limited) continue;
    const double mid = 0.5 * (q_start[j] + q_goal[j]);
    const double shift = planner::WrapAngle(mid) - mid;
    q_start[j] += shift;
    q_goal[j] += shift;
  }
  request.q_start = q_start;
  request.q_goal = q_goal;
  motion->step = planner->Plan(request, seed);
  if (!motion->step.found) return "re-planning failed: " + motion->step.failure;
  motion->moved =
      (planner::SwingPose(r.params, r.holder, r.X_WH, best->q).translation() -
       planner::SwingPose(r.params, r.holder, r.X_WH, p.q.back()).translation())
          .norm();
  return "";
}

// TryPlan at the planned s moved by each of `shifts` in turn (clamped to the
// member) until one succeeds; replaces step's trajectory then
std::string StepReplanner::Impl::PlanTo(
    size_t index, const models::JointVector& q, const std::string& from_member,
    std::uint32_t seed, double max_change, const std::vector<double>& shifts,
    planner::MotionPlanner* planner, sim::ExecutionStep* step) {
  const planner::PlanStep& p = steps[index];
  const double length = model.MemberById(p.target.member).Length();
  std::string first_failure;
  for (const double ds : shifts) {
    Motion m;
    const double s = std::clamp(p.target.s + ds, 0.0, length);
    const std::string why =
        TryPlan(index, q, from_member, s, seed, max_change, planner, &m);
    if (!why.empty()) {
      if (first_failure.empty()) first_failure = why;
      continue;
    }
    step->trajectory.t = m.step.t;
    step->trajectory.q = m.step.q;
    step->approach_start = m.step.approach_start;
    ShiftTurns(params, q, &step->trajectory);
    return fmt::format(
        "re-planned: target moved {:.1f} mm{}, |dq| {:.4f} rad", m.moved * 1e3,
        ds == 0 ? std::string() : fmt::format(" (at s {:+.0f} mm)", ds * 1e3),
        m.change);
  }
  // the planned motion runs unchanged, unless it no longer starts where
  // the robot is (the servos would jump) or no longer ends on the target as
  // the model now has it (a look moved it: it would miss, or worse); then
  // the climb stops here with the reason
  const double jump = (step->trajectory.q.front() - q).cwiseAbs().maxCoeff();
  const double off = Mismatch(index, step->trajectory.q.back());
  if (jump > kMaxStartJump) {
    step->stop = fmt::format(
        "no motion at step {}: re-planning failed ({}), and the planned "
        "motion starts {:.2f} rad from the measured joints",
        index + 1, first_failure, jump);
  } else if (off > kMaxMismatch) {
    step->stop = fmt::format(
        "no motion at step {}: re-planning failed ({}), and the planned "
        "motion ends {:.1f} mm from {}'s modelled axis",
        index + 1, first_failure, off * 1e3, p.target.member);
  }
  return "kept: " + first_failure;
}

// the distance of the swing gripper's grasp centre at joints q, from the
// holder's believed pose, to step `index`'s target axis on the model
double StepReplanner::Impl::Mismatch(size_t index,
                                     const models::JointVector& q) const {
  const models::Member& target = model.MemberById(steps[index].target.member);
  return models::DistanceToAxis(
      planner::SwingPose(params, holder, X_WH, q).translation(), target);
}

namespace {

// what looks for missing members did, looking `from` somewhere, for a
// failure's reason: how many and the members they added (each once)
std::string LooksSummary(const std::vector<SearchLookRecord>& looks,
                         const std::string& from) {
  std::vector<std::string> added;
  for (const SearchLookRecord& r : looks) {
    for (const std::string& id : r.added)
      if (std::find(added.begin(), added.end(), id) == added.end())
        added.push_back(id);
  }
  return fmt::format("looked toward the goal {} {} times, added {}", from,
                     looks.size(),
                     added.empty() ? std::string("nothing")
                                   : fmt::format("{}", fmt::join(added, ", ")));
}

// executes result->plan in `world`, the true scene, closed loop (and
// looking) as `options` say; the execution and outcome into *result
void ExecuteOnTruth(sim::World& world, const models::Truss& truth,
                    const Eigen::Vector3d& goal, double goal_tolerance,
                    const models::ClimbotParams& params,
                    const ClimbOptions& options, ClimbResult* result) {
  sim::ExecutionOptions execution = options.execution;
  // the model as the robot corrects it while it climbs (when it looks)
  models::Truss corrected = result->start.model;
  std::optional<StepReplanner> replanner;
  std::optional<internal::Looker> looker;
  if (options.closed_loop) {
    replanner.emplace(corrected, result->start.placement, result->plan, params,
                      options.planner);
    replanner->PlanRestTo(goal, goal_tolerance);
    execution.before_step = [&replanner](size_t index, const sim::World& w,
                                         std::vector<sim::ExecutionStep>* s) {
      return (*replanner)(index, w, s);
    };
    if (options.look) {
      looker.emplace(world, truth, &corrected, &*replanner, *options.look,
                     params);
      // a climb that goes only as far toward the goal as the model reaches
      // looks further from there
      if (result->toward)
        replanner->LookFurther(options.look->camera, kMaxFurtherLooks);
      // what the robot holds is a fact at every grasp, as at its start
      replanner->OnWeld([&looker, &world](const ClosedGrasp& grasp) {
        return looker->Welded(world, grasp);
      });
      execution.before_approach = [&looker](size_t index, sim::World& w,
                                            sim::ExecutionStep* rest) {
        return (*looker)(index, w, rest);
      };
    }
  }
  result->execution =
      sim::ExecuteClimb(world, truth, ExecutionSteps(result->plan), goal,
                        goal_tolerance, params, execution);
  if (looker) {
    result->looks = looker->records();
    result->welds = looker->welds();
    result->further = looker->further();
  }
  if (replanner) result->rest_plans = replanner->rest_plans();
  const sim::ExecutionResult& e = *result->execution;
  result->outcome = e.success ? "success" : "failure";
  result->failure_kind = e.failure_kind;
  result->failed_step = e.failed_step;
  result->failure_member = e.failure_member;
  result->reason = e.reason;
  // a climb that went only toward the goal says why it ended short of it
  if (!e.success && result->toward && replanner) {
    result->reason += "; after the last step: " + replanner->after_last();
    if (!result->further.empty())
      result->reason +=
          "; " + LooksSummary(result->further, "from where the climb got");
  }
}

// after a failed plan, one as far toward the goal as the search got on the
// model, when that is kMinAdvance nearer than the start; it replaces
// result->plan when found (its reason says what it is)
void PlanToward(const Eigen::Vector3d& goal, double goal_tolerance,
                const models::ClimbotParams& params,
                const ClimbOptions& options, ClimbResult* result) {
  // the grasp the search came nearest the goal with, or, with no graspable
  // position at the goal (no search), the nearest graspable position
  const planner::PlanStatistics& st = result->plan.statistics;
  const std::optional<Eigen::Vector3d>& near =
      st.closest_grasp ? st.closest_grasp : st.nearest_candidate;
  if (!near) return;
  const Eigen::Vector3d toward = *near;
  const double d = (toward - goal).norm();
  if (d <= goal_tolerance) return;
  const Eigen::Vector3d start =
      internal::BelievedStartPose(result->start.model, result->start.placement,
                                  params)
          .translation();
  if ((start - goal).norm() - d < kMinAdvance) return;
  planner::PlanResult plan =
      planner::PlanClimb(result->start.model, result->start.placement, toward,
                         0.01, params, options.planner);
  if (!plan.found) return;
  plan.reason = fmt::format(
      "a plan only as far toward the goal as the model reaches, {:.2f} m "
      "from it; the robot looks further from there",
      d);
  result->plan = std::move(plan);
  result->toward = true;
}

}  // namespace

ClimbResult Climb(const models::Truss& truth, const models::Truss& model,
                  const models::RobotPlacement& start,
                  const Eigen::Vector3d& goal, double goal_tolerance,
                  const models::ClimbotParams& params,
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
  // the true scene the robot climbs in, the robot at its true start grasp
  std::optional<sim::World> true_scene;
  auto true_world = [&]() -> sim::World& {
    if (!true_scene) {
      sim::SceneOptions scene = options.scene;
      scene.robot = params;
      true_scene.emplace(sim::BuildScene(truth, start, scene), "true scene");
    }
    return *true_scene;
  };
  auto plan = [&] {
    result.plan =
        planner::PlanClimb(result.start.model, result.start.placement, goal,
                           goal_tolerance, params, options.planner);
    return result.plan.found;
  };
  plan();
  // no plan on the model: the robot looks for what the model lacks, unless
  // the search reached the goal's member (then it lacks nothing there: the
  // motions or the budget failed)
  const planner::PlanStatistics& st = result.plan.statistics;
  const bool search = !result.plan.found && options.look &&
                      options.closed_loop && !st.time_limit_reached &&
                      st.closest_to_goal > goal_tolerance;
  if (search) {
    result.searches = internal::LookForMissing(
        true_world(), truth, &result.start.model, result.start.placement, goal,
        params, options.planner, *options.look, plan);
  }
  // still none: climb as far toward the goal as the model reaches, and
  // look further from there (StepReplanner::LookFurther)
  if (search && !result.plan.found)
    PlanToward(goal, goal_tolerance, params, options, &result);
  result.plan_seconds = Seconds(t);
  if (!result.plan.found) {
    result.outcome = "failure";
    // a stop by the wall clock is no property of the truss or the planner:
    // a kind of its own, so that sweeps can tell it from "no plan"
    result.failure_kind =
        result.plan.statistics.time_limit_reached ? "time limit" : "no plan";
    result.reason = result.plan.reason.rfind("no plan", 0) == 0
                        ? result.plan.reason
                        : "no plan: " + result.plan.reason;
    if (search && result.failure_kind == "no plan")
      result.reason +=
          "; " + (result.searches.empty()
                      ? "no view toward the goal could be reached on the model"
                      : LooksSummary(result.searches, "from the start"));
    return result;
  }

  // execute in the TRUE scene
  t = std::chrono::steady_clock::now();
  ExecuteOnTruth(true_world(), truth, goal, goal_tolerance, params, options,
                 &result);
  result.execute_seconds = Seconds(t);
  return result;
}

}  // namespace climb::scenarios
