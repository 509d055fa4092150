#include "look.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "sensors/noise.h"
#include "sensors/scan.h"
#include "tem/mapping.h"

namespace climb::scenarios::internal {
namespace {

// A modelled member whose axis passes this close to the jaws' centre (m),
// and this parallel to them (rad), already runs through them: the robot's
// belief of its closed gripper agrees with the truth to ~0.2 mm and 0.01°
// (measured along exp2's climb), a look's refit with the truth to ~0.1 mm;
// a member 2 mm off is what neither leaves, yet it moves no planned grasp
// out of the capture tolerance.
constexpr double kWeldAgrees = 0.002;
constexpr double kWeldAgreesAngle = 0.5 * M_PI / 180;
// A look's refit that moves the target's axis at the planned grasp further
// than the capture tolerance (m) has the rest of the climb planned afresh
constexpr double kMovedGrasp = 0.010;

// the distance of p from the nearest true axis (m)
double OffsetFromTruth(const models::Truss& truth, const Eigen::Vector3d& p) {
  double best = std::numeric_limits<double>::infinity();
  for (const models::Member& m : truth.members)
    best = std::min(best, models::DistanceToAxis(p, m));
  return best;
}

// Whether the model explains p by something other than member `target`:
// p lies within `margin` of a modelled linker or of another member's
// surface. A member ends on a linker, and other members start there, within
// the refit's band of the target's surface; their points would pull it.
bool OtherStructure(const models::Truss& model, size_t target,
                    const Eigen::Vector3d& p, double margin) {
  for (size_t i = 0; i < model.members.size(); ++i) {
    const models::Member& m = model.members[i];
    if (i != target && models::DistanceToAxis(p, m) <= m.radius + margin)
      return true;
  }
  for (const models::Linker& l : model.linkers) {
    if (l.Contains(p, margin)) return true;
  }
  return false;
}

// the points of `in` within the band of the target's axis that the model
// does not explain otherwise, with their σ (or `sigma` when in has none)
void AddTargetPoints(const std::vector<Eigen::Vector3f>& in,
                     const std::vector<float>& sigmas, float sigma,
                     const models::Truss& model, size_t target, double band,
                     tem::WeightedPoints* out) {
  const models::Member& m = model.members[target];
  const double reach = m.radius + band;
  for (size_t i = 0; i < in.size(); ++i) {
    const Eigen::Vector3d p = in[i].cast<double>();
    if (models::DistanceToAxis(p, m) > reach) continue;
    if (OtherStructure(model, target, p, kOtherMargin)) continue;
    out->points.push_back(in[i]);
    out->sigma.push_back(sigmas.empty() ? sigma : sigmas[i]);
  }
}

}  // namespace

tem::HeldGrasp JawsGrasp(const Eigen::Isometry3d& X_WG, double radius,
                         const models::ClimbotParams& params) {
  tem::HeldGrasp held;
  held.centre = X_WG.translation();
  held.direction = X_WG.linear().col(0);
  held.radius = radius;
  held.half_width = params.gripper_diameter / 2;
  held.hidden = 2 * params.gripper_diameter;
  return held;
}

Eigen::Isometry3d MountPose(const Eigen::Vector3d& mount) {
  Eigen::Isometry3d X_GO = Eigen::Isometry3d::Identity();
  X_GO.linear() = Eigen::Vector3d(1, -1, -1).asDiagonal();
  X_GO.translation() = mount;
  return X_GO;
}

tem::WeightedPoints TakeFrames(sim::World& world, sensors::Renderer& renderer,
                               const models::Truss& truth,
                               const sensors::HandCamera& cam,
                               const Eigen::Isometry3d& X_WO,
                               std::uint64_t seed) {
  sensors::ScanOptions scan;
  scan.sensor.camera = cam.camera;
  scan.sensor.noise = cam.noise;
  scan.sensor.trajectory.type = "poses";
  scan.sensor.trajectory.poses.assign(static_cast<size_t>(cam.frames), X_WO);
  scan.sensor.trajectory.frames = cam.frames;
  scan.seed = seed;
  scan.masks = true;
  const models::CameraIntrinsics K = sensors::Intrinsics(cam.camera);
  // the camera does not move while it takes its frames
  const Eigen::Isometry3d X_OW = X_WO.inverse();
  tem::WeightedPoints points;
  sensors::Scan(world, renderer, truth, scan, [&](const sensors::ScanFrame& f) {
    models::DepthImage depth = f.depth;
    if (f.mask) sensors::DropRobotPixels(*f.mask, &depth);
    for (const Eigen::Vector3f& p : tem::BackProject(
             depth, K, f.X_WO, cam.camera.min_range, cam.camera.max_range)) {
      const double z = (X_OW * p.cast<double>()).z();
      points.points.push_back(p);
      points.sigma.push_back(
          static_cast<float>(sensors::AxialSigma(cam.noise, K, z, 0.0)));
    }
  });
  return points;
}

Looker::Looker(sim::World& world, const models::Truss& truth,
               models::Truss* model, StepReplanner* replanner,
               const LookOptions& options, const models::ClimbotParams& params)
    : truth_(truth),
      model_(model),
      replanner_(replanner),
      options_(options),
      params_(params),
      renderer_(world) {}

tem::WeightedPoints Looker::Look(size_t index, sim::World& world, int swing,
                                 LookRecord* record) {
  const sensors::HandCamera& cam = options_.camera;
  const Eigen::Isometry3d X_WO = world.GraspPose(swing) * MountPose(cam.mount);
  // each look its own noise stream: the run's seed mixed with the step
  tem::WeightedPoints points =
      TakeFrames(world, renderer_, truth_, cam, X_WO,
                 options_.seed * 0x9E3779B97F4A7C15ull + index);
  record->frames = cam.frames;
  record->points = points.points.size();
  return points;
}

std::string Looker::operator()(size_t index, sim::World& world,
                               sim::ExecutionStep* rest) {
  if (replanner_->IsLookStep(index))
    return LookFurther(index, world, rest->swing);
  const auto t0 = std::chrono::steady_clock::now();
  const planner::PlanStep* planned = replanner_->Planned(index);
  if (!planned) return "not looked: not a step of the plan";
  const planner::PlanStep& p = *planned;
  LookRecord record;
  record.step = static_cast<int>(index) + 1;
  record.member = p.target.member;
  const tem::WeightedPoints seen = Look(index, world, rest->swing, &record);
  std::string said = "looked: " + std::to_string(record.points) + " points";
  const auto found = model_->FindMember(p.target.member);
  double moved = 0;  // how far the refit moved the axis at the grasp (m)
  if (!found) {
    record.why = "the target is not in the model";
    said += ", " + record.why;
  } else {
    said += Refit(*found, p.target.s, seen, &record, &moved);
  }
  // what the look shows that the model lacks
  for (const models::Member& m : tem::FindUnmodelledMembers(
           seen.points, *model_, kOtherMargin, options_.view, options_.tem)) {
    model_->members.push_back(m);
    record.added.push_back(m.id);
  }
  if (!record.added.empty())
    said += fmt::format(", added {}", fmt::join(record.added, ", "));
  std::vector<size_t> changed;
  if (record.refitted) changed.push_back(*found);
  for (size_t i = model_->members.size() - record.added.size();
       i < model_->members.size(); ++i)
    changed.push_back(i);
  if (!changed.empty())
    UpdateLinkers(changed, seen, world.JointPositions(), &record);
  if (!record.linkers_added.empty() || !record.linkers_grown.empty())
    said +=
        fmt::format(", linkers added {}, grown {}", record.linkers_added.size(),
                    record.linkers_grown.size());
  if (record.refitted || !record.added.empty()) {
    // new members may open another way; so may a grasp moved further than
    // the capture tolerance, as the plan's later grasps on that member and
    // the steps from it rest on where the model had it
    std::string plan_rest;
    if (!record.added.empty()) {
      plan_rest = "a look added members";
    } else if (moved > kMovedGrasp) {
      plan_rest = fmt::format("a look moved the grasp on {} {:.0f} mm",
                              record.member, moved * 1e3);
    }
    replanner_->ModelChanged(plan_rest);
  }
  said += "; " + replanner_->ReplanApproach(index, world, rest);
  record.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
          .count();
  records_.push_back(record);
  return said;
}

WeldFact Looker::Welded(const sim::World& world, const ClosedGrasp& grasp) {
  const auto t0 = std::chrono::steady_clock::now();
  // the jaws measure the radius of what they hold
  const std::optional<std::string> held = world.HeldMember(grasp.gripper);
  const double radius = truth_.MemberById(held ? *held : grasp.planned).radius;
  WeldFact fact;
  WeldRecord record = ModelClosedGrasp(grasp, radius, options_.cloud,
                                       options_.tem, params_, model_, &fact);
  if (record.added || !record.replaced.empty() ||
      !record.linkers_clipped.empty())
    replanner_->ModelChanged(
        record.added           ? "a grasp added " + record.member
        : !fact.merged.empty() ? "a grasp merged members into " + record.member
                               : "");
  record.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
          .count();
  welds_.push_back(record);
  return fact;
}

std::string Looker::LookFurther(size_t index, sim::World& world, int swing) {
  const auto t0 = std::chrono::steady_clock::now();
  SearchLookRecord r;
  r.step = static_cast<int>(index) + 1;
  r.view = static_cast<int>(further_.size()) + 1;
  r.q = world.JointPositions();
  LookRecord look;
  const tem::WeightedPoints seen = Look(index, world, swing, &look);
  r.frames = look.frames;
  r.points = look.points;
  for (const models::Member& m : tem::FindUnmodelledMembers(
           seen.points, *model_, kOtherMargin, options_.view, options_.tem)) {
    model_->members.push_back(m);
    r.added.push_back(m.id);
  }
  if (!r.added.empty()) {
    replanner_->ModelChanged(fmt::format("a look toward the goal added {}",
                                         fmt::join(r.added, ", ")));
  }
  r.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
          .count();
  further_.push_back(r);
  return fmt::format("looked toward the goal: {} points, added {}", r.points,
                     r.added.empty()
                         ? std::string("nothing")
                         : fmt::format("{}", fmt::join(r.added, ", ")));
}

void Looker::UpdateLinkers(const std::vector<size_t>& changed,
                           const tem::WeightedPoints& seen,
                           const models::JointVector& q, LookRecord* record) {
  const tem::LinkerOptions options;  // as the model's were measured
  std::vector<Eigen::Vector3f> ends;
  for (const size_t i : changed) {
    ends.push_back(model_->members[i].a.cast<float>());
    ends.push_back(model_->members[i].b.cast<float>());
  }
  // what ModelLinkers reads at those ends' nodes: points within its search
  // radius of a node's centre, itself within that radius of its ends
  const float reach = static_cast<float>(2 * options.search_radius);
  tem::PointCloud near;
  auto take = [&](const std::vector<Eigen::Vector3f>& points) {
    for (const Eigen::Vector3f& p : points) {
      for (const Eigen::Vector3f& e : ends) {
        if ((p - e).squaredNorm() <= reach * reach) {
          near.points.push_back(p);
          break;
        }
      }
    }
  };
  take(seen.points);
  take(options_.cloud.points);
  const tem::LinkerUpdate u = tem::UpdateLinkers(near, model_->members, changed,
                                                 options, &model_->linkers);
  record->linkers_added = u.added;
  record->linkers_grown = u.grown;
  if (u.added.empty() && u.grown.empty()) return;
  // where the robot is, no linker can be
  record->linkers_clipped =
      ClipLinkersAt(replanner_->BelievedGripper1(q), q, params_, model_);
}

// refits the target (model member `target`) on the look's points and the
// scan's near it; records the planned grasp's offsets before and after
std::string Looker::Refit(size_t target, double s,
                          const tem::WeightedPoints& seen, LookRecord* record,
                          double* moved) {
  models::Member& m = model_->members[target];
  const Eigen::Vector3d at = m.PointAt(s);
  record->offset_before = OffsetFromTruth(truth_, at);
  tem::TemOptions refit_options = options_.tem;
  refit_options.refit_band = options_.band;
  refit_options.refit_iterations = options_.iterations;
  tem::WeightedPoints points;
  AddTargetPoints(seen.points, seen.sigma, 0, *model_, target, options_.band,
                  &points);
  AddTargetPoints(options_.cloud.points, {},
                  static_cast<float>(options_.cloud_sigma), *model_, target,
                  options_.band, &points);
  const tem::WeightedRefit refit =
      tem::RefitMemberWeighted(m, points, at, refit_options);
  record->surface_points = refit.points;
  record->refitted = refit.accepted;
  record->why = refit.why;
  if (refit.accepted) {
    m = refit.member;
    *moved = refit.axis_shift;
  }
  record->offset_after = OffsetFromTruth(truth_, m.PointAt(s));
  return refit.accepted ? fmt::format(", refit {} moved {:.1f} mm", m.id,
                                      refit.axis_shift * 1e3)
                        : fmt::format(", {} kept: {}", m.id, refit.why);
}

}  // namespace climb::scenarios::internal

namespace climb::scenarios {

WeldRecord ModelClosedGrasp(const ClosedGrasp& grasp, double radius,
                            const tem::PointCloud& cloud,
                            const tem::TemOptions& tem,
                            const models::ClimbotParams& params,
                            models::Truss* model, WeldFact* fact) {
  WeldRecord record;
  record.step = static_cast<int>(grasp.step) + 1;
  record.member = grasp.planned;
  record.offset_before = std::numeric_limits<double>::infinity();
  *fact = {grasp.planned, {}};
  const Eigen::Vector3d x = grasp.X_WG.linear().col(0);
  bool agrees = false;
  if (const auto found = model->FindMember(grasp.planned)) {
    const models::Member& m = model->members[*found];
    record.offset_before = models::DistanceToAxis(grasp.X_WG.translation(), m);
    const double angle =
        std::acos(std::min(1.0, std::abs(x.dot(m.Direction()))));
    agrees = record.offset_before <= internal::kWeldAgrees &&
             angle <= internal::kWeldAgreesAngle;
    record.length = m.Length();
  }
  if (!agrees) {
    const tem::HeldMemberResult put = tem::AddHeldMember(
        cloud, model->members, internal::JawsGrasp(grasp.X_WG, radius, params),
        tem);
    model->members = put.members;
    models::Member& m = model->members[put.held];
    // it keeps the planned id where it took that member's place
    const auto& r = put.replaced;
    if (std::find(r.begin(), r.end(), grasp.planned) != r.end())
      m.id = grasp.planned;
    fact->member = m.id;
    for (const std::string& id : r)
      if (id != m.id) fact->merged.push_back(id);
    record.member = m.id;
    record.added = put.added;
    record.replaced = put.replaced;
    record.length = m.Length();
  }
  record.linkers_clipped = ClipLinkersAt(grasp.X_WG1, grasp.q, params, model);
  return record;
}

}  // namespace climb::scenarios
