#include "grasp_search.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <queue>

#include "models/check.h"

namespace climb::planner::internal {
namespace {

using models::JointVector;

constexpr const char* kScope = "planner";
constexpr size_t kMaxFailedSteps = 20;
// steps added to a grasp's position-only estimate when no route over the
// sampled (5°) orientations reaches the goal: the sampling may have missed
// one, so the grasp stays in the search, behind those with a route
constexpr int kNoTurnPenalty = 2;
// the estimate of a grasp from which the search found no step
constexpr int kDeadEnd = 1000;

double Seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
      .count();
}

HoldKey KeyOf(const Hold& h) {
  if (!h.holding) return {-1, 0, 0};
  // grasps closer than 1 mm and 1° are the same grasp
  return {static_cast<int>(h.member), std::llround(h.s * 1e3),
          std::llround(WrapAngle(h.angle) * 180 / M_PI) % 360};
}
// the same configuration (to 1 nrad: round-off) is the same node, if the
// same gripper moved last (that decides which one swings next: without it,
// the first of two such nodes would hide the other's successors). Nearby
// configurations are not merged: a step that reached a node found by
// another path would end where that path's IK put the joints, up to
// microns off its own target grasp
NodeKey KeyOf(const std::array<Hold, 2>& h, const JointVector& q, int moved) {
  std::array<long long, 5> k;
  for (int j = 0; j < 5; ++j) k[j] = std::llround(q[j] * 1e9);
  return {KeyOf(h[0]), KeyOf(h[1]), k, moved};
}

BaseKey BaseKeyOf(const Hold& h, int base) {
  return BaseKey{base, h.candidate, h.flipped,
                 std::llround(WrapAngle(h.angle) * 1e9)};
}

// a start grasp's slot in start_links_ and start_z_: its gripper − 1
size_t StartSlot(const Hold& h) {
  return static_cast<size_t>(-h.candidate - 1);
}

Grasp ToGrasp(const models::Truss& truss, const Hold& h, int gripper) {
  return {gripper, truss.members[h.member].id, h.s, WrapAngle(h.angle)};
}

std::string Describe(const models::Truss& truss, const Hold& h) {
  if (!h.holding) return "free";
  return fmt::format("{}@{:.2f}", truss.members[h.member].id, h.s);
}

// an entry of the A* open list: the lowest f first, then the deepest, then
// the first queued
struct Open {
  double f, g;
  long long order;
  int node;
};
struct OpenAfter {
  bool operator()(const Open& a, const Open& b) const {
    if (a.f != b.f) return a.f > b.f;
    if (a.g != b.g) return a.g < b.g;  // deeper first among equals
    return a.order > b.order;
  }
};

}  // namespace

GraspSearch::GraspSearch(const models::Truss& truss,
                         const Eigen::Vector3d& goal, double goal_tolerance,
                         const models::ClimbotParams& params,
                         const PlannerOptions& options)
    : t0_(Clock::now()),
      truss_(truss),
      goal_(goal),
      goal_tolerance_(goal_tolerance),
      params_(params),
      options_(options) {
  options.Validate();
  models::RequireField(goal_tolerance > 0 && std::isfinite(goal_tolerance),
                       kScope, "goal_tolerance", goal_tolerance,
                       "a positive number of metres");
  stats_.seed = options.seed;
}

GraspSearch::GraspSearch(const models::Truss& truss,
                         const models::RobotPlacement& start,
                         const Eigen::Vector3d& goal, double goal_tolerance,
                         const models::ClimbotParams& params,
                         const PlannerOptions& options)
    : GraspSearch(truss, goal, goal_tolerance, params, options) {
  // the start: one gripper holds, the robot straight (throws on a bad start)
  root_base_ = start.gripper;
  root_.hold[start.gripper - 1] = StartHold(start);
  start_z_[start.gripper - 1] =
      models::GraspFrame(truss.MemberById(start.member), start.s, start.angle)
          .linear()
          .col(2);
}

GraspSearch::GraspSearch(const models::Truss& truss, const HeldStart& start,
                         const Eigen::Vector3d& goal, double goal_tolerance,
                         const models::ClimbotParams& params,
                         const PlannerOptions& options)
    : GraspSearch(truss, goal, goal_tolerance, params, options) {
  models::RequireField(start.base == 1 || start.base == 2, kScope, "start.base",
                       start.base, "gripper 1 or 2");
  if (!start.q.allFinite() || !start.X_WB.matrix().allFinite())
    throw std::invalid_argument(
        "planner: the held start's joints or base pose are not finite");
  // the I joints in (−π, π], where the search plans them
  root_.q = start.q;
  for (int j = 0; j < 5; ++j)
    if (!params.limits[j].limited) root_.q[j] = WrapAngle(root_.q[j]);
  root_base_ = start.base;
  const int other = 3 - start.base;
  root_.hold[start.base - 1] =
      HeldHold(start.base, start.members[start.base - 1], start.X_WB);
  root_.hold[other - 1] =
      HeldHold(other, start.members[other - 1],
               SwingPose(params, start.base, start.X_WB, root_.q));
  for (int g = 0; g < 2; ++g) start_z_[g] = root_.hold[g].X_WG.linear().col(2);
}

PlanResult GraspSearch::Run() {
  // the heuristic first: without a chain of candidates to the goal there is
  // no need for the planner's scene
  std::string reason;
  if (!BuildHeuristic(&reason)) return Finish(reason);
  motion_ = std::make_unique<MotionPlanner>(truss_, params_, options_.motion);
  if (!StartValid(&reason)) return Finish(reason);
  AddNode(root_);

  // the lazy search from the start node
  std::vector<int> path;
  const bool solved = Search(&path, &reason);
  stats_.graph_nodes = static_cast<int>(nodes_.size());
  stats_.validity_checks = motion_->validity_checks();
  stats_.mujoco_checks = motion_->check_counts().mujoco;
  stats_.search_seconds = Seconds(t0_) - stats_.candidates_seconds;
  if (!solved) return Finish(reason);

  // the plan: the first step's base grasp (the start grasp of a
  // one-gripper start), then each step's target
  const int first = path.empty() ? root_base_ : 3 - edges_[path.front()].swing;
  result_.grasps.push_back(ToGrasp(truss_, root_.hold[first - 1], first));
  for (const int eid : path) {
    result_.steps.push_back(edges_[eid].step);
    result_.grasps.push_back(edges_[eid].step.target);
  }
  result_.found = true;
  return Finish("");
}

PlanResult GraspSearch::Finish(std::string reason) {
  result_.reason = std::move(reason);
  stats_.closest_to_goal = closest_d_;
  if (std::isfinite(closest_d_)) stats_.closest_grasp = closest_.p_WG;
  stats_.total_seconds = Seconds(t0_);
  return result_;
}

// the start grasp of a one-gripper start, the robot straight (throws for a
// start that does not fit the truss)
Hold GraspSearch::StartHold(const models::RobotPlacement& start) const {
  const Eigen::Isometry3d X_WG1 = sim::PlacementPose(truss_, start, params_);
  Hold h0;
  h0.holding = true;
  h0.candidate = -start.gripper;
  h0.member = *truss_.FindMember(start.member);
  h0.s = start.s;
  h0.angle = start.angle;
  h0.p_WG = truss_.members[h0.member].PointAt(start.s);
  h0.X_WG = start.gripper == 1
                ? X_WG1
                : X_WG1 * models::ForwardKinematics(params_, root_.q);
  return h0;
}

// a start grasp of a held start: gripper `gripper` at X_WG on `member`,
// where along it and at which angle read from the pose (throws when the
// truss has no such member or the grasp centre is off its axis)
Hold GraspSearch::HeldHold(int gripper, const std::string& member,
                           const Eigen::Isometry3d& X_WG) const {
  const std::optional<size_t> index = truss_.FindMember(member);
  if (!index) {
    throw std::invalid_argument(fmt::format(
        "planner: gripper {} holds '{}', which the truss does not have",
        gripper, member));
  }
  const models::Member& m = truss_.members[*index];
  Hold h;
  h.holding = true;
  h.candidate = -gripper;
  h.member = *index;
  const double offset = models::DistanceToAxis(X_WG.translation(), m, &h.s);
  if (offset > kMaxHeldOffset) {
    throw std::invalid_argument(fmt::format(
        "planner: gripper {}'s grasp centre is {:.0f} mm from the axis of {}, "
        "which it holds (at most {:.0f} mm)",
        gripper, offset * 1e3, member, kMaxHeldOffset * 1e3));
  }
  // the angle of the jaws' approach axis z around the member
  const Eigen::Vector3d axis = m.Direction();
  const Eigen::Vector3d e0 = models::ReferencePerpendicular(axis);
  const Eigen::Vector3d z = X_WG.linear().col(2);
  h.angle = std::atan2(z.dot(axis.cross(e0)), z.dot(e0));
  h.flipped = X_WG.linear().col(0).dot(axis) < 0;
  h.p_WG = X_WG.translation();
  h.X_WG = X_WG;
  return h;
}

// ------------------------------------------------------------ heuristic --

// grasp candidates and the hop-count heuristic over them; false with the
// reason when no chain of candidates can lead from the start to the goal
bool GraspSearch::BuildHeuristic(std::string* reason) {
  found_ = FindGraspCandidates(truss_, params_, options_.grasps);
  const std::vector<GraspCandidate>& cands = found_.candidates;
  result_.members = found_.members;
  stats_.grasp_candidates = static_cast<int>(cands.size());
  if (!SeedGoal(reason)) {
    stats_.candidates_seconds = Seconds(t0_);
    return false;
  }
  LinkCandidates();
  CountHops();
  // the candidates one step may join from each start grasp, then the hops
  // over orientations as well
  std::vector<std::string> held;
  for (const Hold& h : root_.hold) {
    if (!h.holding) continue;
    const models::Member& m = truss_.members[h.member];
    held.push_back(m.id);
    for (size_t j = 0; j < cands.size(); ++j) {
      if (MayReachEither(nullptr, h.p_WG, m.Direction(), cands[j]))
        start_links_[StartSlot(h)].push_back(static_cast<int>(j));
    }
  }
  turns_.emplace(truss_, cands, links_, hops_, chain_);
  stats_.candidates_seconds = Seconds(t0_);
  if (Heuristic(root_.hold, 0) != kUnreachable) return true;
  *reason = fmt::format(
      "goal unreachable from any member: no chain of graspable positions, "
      "each within one step of the chain's reach (shoulder to wrist "
      "{:.3f}-{:.3f} m, at most {:.3f} m grasp to grasp) of the last, links "
      "the start on {} to the goal",
      chain_.r_min, chain_.r_max, params_.StraightLength(),
      fmt::join(held, " and "));
  return false;
}

// the candidates within the goal's tolerance are 0 hops from it; false with
// the reason when there are none
bool GraspSearch::SeedGoal(std::string* reason) {
  const std::vector<GraspCandidate>& cands = found_.candidates;
  double nearest_goal = std::numeric_limits<double>::infinity();
  std::string nearest_goal_member;
  hops_.assign(cands.size(), kUnreachable);
  bool any = false;
  for (size_t i = 0; i < cands.size(); ++i) {
    const double d = (cands[i].p_W - goal_).norm();
    if (d < nearest_goal) {
      nearest_goal = d;
      nearest_goal_member = cands[i].member_id;
      stats_.nearest_candidate = cands[i].p_W;
    }
    if (d <= goal_tolerance_) {
      hops_[i] = 0;
      any = true;
    }
  }
  if (any) {
    stats_.nearest_candidate.reset();
    return true;
  }
  *reason = fmt::format(
      "goal unreachable from any member: no graspable position within "
      "{:.3f} m of the goal ({:.3f} {:.3f} {:.3f}); the nearest candidate is "
      "{:.3f} m away{}",
      goal_tolerance_, goal_.x(), goal_.y(), goal_.z(), nearest_goal,
      nearest_goal_member.empty() ? " (there are none)"
                                  : " on " + nearest_goal_member);
  return false;
}

bool GraspSearch::MayReachEither(const GraspCandidate* from,
                                 const Eigen::Vector3d& p,
                                 const Eigen::Vector3d& axis,
                                 const GraspCandidate& to) const {
  return MayReach(truss_, chain_, from, p, axis, to) ||
         (chain_.d_base != chain_.d_swing &&
          MayReach(truss_, chain_swapped_, from, p, axis, to));
}

// which candidates one step can join at all (the chain's geometry, both
// grippers as base): successors are looked for only among these, and the
// hop count over them bounds the steps to the goal from below
void GraspSearch::LinkCandidates() {
  chain_ = ChainReachOf(params_);
  chain_swapped_ = chain_;
  std::swap(chain_swapped_.d_base, chain_swapped_.d_swing);
  const std::vector<GraspCandidate>& cands = found_.candidates;
  const size_t n = cands.size();
  links_.assign(n, {});
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d axis = truss_.members[cands[i].member].Direction();
    for (size_t j = 0; j < n; ++j) {
      if (j != i && MayReachEither(&cands[i], cands[i].p_W, axis, cands[j]))
        links_[i].push_back(static_cast<int>(j));
    }
  }
}

// hops to the goal over the (symmetric up to the sampling margin) links,
// walked backwards from the goal's candidates: hops[i] = 1 + min over j
// reachable from i
void GraspSearch::CountHops() {
  const size_t n = links_.size();
  std::deque<size_t> queue;
  for (size_t i = 0; i < n; ++i)
    if (hops_[i] == 0) queue.push_back(i);
  std::vector<std::vector<int>> reached_from(n);
  for (size_t i = 0; i < n; ++i)
    for (const int j : links_[i])
      reached_from[j].push_back(static_cast<int>(i));
  while (!queue.empty()) {
    const size_t j = queue.front();
    queue.pop_front();
    for (const int i : reached_from[j]) {
      if (hops_[i] == kUnreachable) {
        hops_[i] = hops_[j] + 1;
        queue.push_back(i);
      }
    }
  }
}

int GraspSearch::HopsFrom(const Hold& h) const {
  if (!h.holding) return kUnreachable;
  if (h.candidate >= 0) return hops_[h.candidate];
  if ((h.p_WG - goal_).norm() <= goal_tolerance_) return 0;
  int best = kUnreachable;
  for (const int j : start_links_[StartSlot(h)])
    if (hops_[j] != kUnreachable) best = std::min(best, hops_[j] + 1);
  return best;
}

int GraspSearch::TurnsFrom(const Hold& h) const {
  if (!h.holding) return kUnreachable;
  if ((h.p_WG - goal_).norm() <= goal_tolerance_) return 0;
  const int by_position = HopsFrom(h);
  if (by_position == kUnreachable) return kUnreachable;
  const int by_turn = h.candidate >= 0
                          ? turns_->From(h.candidate, h.angle)
                          : turns_->FromPose(h.p_WG, start_z_[StartSlot(h)],
                                             start_links_[StartSlot(h)]);
  // no route over the sampled orientations: the position's count, made
  // worse (the sampling may have missed one)
  if (by_turn == kUnreachable) return by_position + kNoTurnPenalty;
  return std::max(by_turn, by_position);
}

bool GraspSearch::IsGoal(const std::array<Hold, 2>& h) const {
  for (const Hold& x : h)
    if (x.holding && (x.p_WG - goal_).norm() <= goal_tolerance_) return true;
  return false;
}

// steps alternate between the grippers, and the swing gripper lands within
// one hop of the base: from a node whose next base (the gripper that moved
// last) is k hops from the goal, at least k steps remain
int GraspSearch::Heuristic(const std::array<Hold, 2>& h, int moved) const {
  if (IsGoal(h)) return 0;
  if (moved == 0) return std::min(TurnsFrom(h[0]), TurnsFrom(h[1]));
  return TurnsFrom(h[moved - 1]);
}

// the node's heuristic, raised by what the search learned of its base grasp
int GraspSearch::Estimate(const Node& node) const {
  if (node.moved == 0 || node.h == 0) return node.h;
  const Hold& b = node.hold[node.moved - 1];
  if (b.candidate < 0) return node.h;
  const auto it = learned_.find(BaseKeyOf(b, node.moved));
  return it == learned_.end() ? node.h : std::max(node.h, it->second);
}

// ---------------------------------------------------------------- graph --

// the node's id; a node new to the graph gets its heuristic, and its grasps
// count for how close the search came to the goal
int GraspSearch::AddNode(Node node) {
  const NodeKey key = KeyOf(node.hold, node.q, node.moved);
  auto it = index_.find(key);
  if (it != index_.end()) return it->second;
  const int id = static_cast<int>(nodes_.size());
  node.h = Heuristic(node.hold, node.moved);
  for (const Hold& x : node.hold) {
    if (x.holding) {
      reached_members_.insert(x.member);
      const double d = (x.p_WG - goal_).norm();
      if (d < closest_d_) {
        closest_d_ = d;
        closest_ = x;
      }
    }
  }
  nodes_.push_back(std::move(node));
  index_[key] = id;
  return id;
}

StepRequest GraspSearch::RequestFor(const Node& from, int swing,
                                    const Hold& target,
                                    const JointVector& q_goal) const {
  const int base = 3 - swing;
  StepRequest r;
  r.base = base;
  r.X_WB = from.hold[base - 1].X_WG;
  r.base_member = truss_.members[from.hold[base - 1].member].id;
  const Hold& old = from.hold[swing - 1];
  r.from_member = old.holding ? truss_.members[old.member].id : "";
  r.target_member = truss_.members[target.member].id;
  r.q_start = from.q;
  r.q_goal = q_goal;
  return r;
}

StepRequest GraspSearch::RequestOf(const Edge& e) const {
  return RequestFor(nodes_[e.from], e.swing, nodes_[e.to].hold[e.swing - 1],
                    nodes_[e.to].q);
}

std::vector<GraspSearch::Target> GraspSearch::TargetsFor(
    const Hold& base_hold, int base, const Eigen::Isometry3d& X_WB) const {
  const std::vector<GraspCandidate>& cands = found_.candidates;
  std::vector<Target> out;
  const std::vector<int>& near = base_hold.candidate >= 0
                                     ? links_[base_hold.candidate]
                                     : start_links_[StartSlot(base_hold)];
  for (const int c : near) {
    // a target from which the goal is out of reach cannot be on a plan
    if (hops_[c] == kUnreachable) continue;
    Target t;
    t.candidate = c;
    t.sols = GraspInverseKinematics(params_, base, X_WB,
                                    truss_.members[cands[c].member], cands[c].s,
                                    options_.grasps.angle_step);
    // grasps at closed orientations are never taken
    t.sols.erase(std::remove_if(t.sols.begin(), t.sols.end(),
                                [&](const GraspIkSolution& sol) {
                                  return !cands[c].AngleOpen(sol.angle);
                                }),
                 t.sols.end());
    if (t.sols.empty()) continue;
    t.ok.assign(t.sols.size(), -1);
    out.push_back(std::move(t));
  }
  return out;
}

// successors of a node: for the gripper that did not move last, per
// reachable candidate and grasp angle the IK solution (branch, jaw
// orientation) with the least joint motion whose grasp is collision-free
// and whose straight approach is within reach: one step per target grasp
// keeps the graph small (the other branches only add longer motions to the
// same grasp)
void GraspSearch::Expand(int id) {
  ++stats_.expansions;
  nodes_[id].expanded = true;
  // a copy: adding nodes moves nodes_
  const Node node = nodes_[id];
  for (int swing = 1; swing <= 2; ++swing) ExpandSwing(id, node, swing);
}

// the steps of gripper `swing` from node `id`, and what they teach about
// the base grasp
void GraspSearch::ExpandSwing(int id, const Node& node, int swing) {
  const int base = 3 - swing;
  const Hold& base_hold = node.hold[base - 1];
  if (swing == node.moved || !base_hold.holding) return;
  const Eigen::Isometry3d X_WB = node.hold[base - 1].X_WG;
  const Hold& old = node.hold[swing - 1];
  // one straight retreat serves every target of this swing
  {
    Hold any;
    any.member = old.holding ? old.member : base_hold.member;
    if (!motion_->RetreatValid(RequestFor(node, swing, any, node.q))) return;
  }
  // a candidate base grasp's targets are found once
  std::vector<Target> fresh;
  std::vector<Target>* targets = &fresh;
  if (base_hold.candidate >= 0) {
    const BaseKey key = BaseKeyOf(base_hold, base);
    auto it = targets_of_.find(key);
    if (it == targets_of_.end())
      it = targets_of_.emplace(key, TargetsFor(base_hold, base, X_WB)).first;
    targets = &it->second;
  } else {
    fresh = TargetsFor(base_hold, base, X_WB);
  }
  int best = kUnreachable;  // the best successor's estimate
  for (Target& t : *targets)
    best = std::min(best, AddSteps(id, node, swing, &t));
  if (base_hold.candidate >= 0) {
    int& l = learned_[BaseKeyOf(base_hold, base)];
    l = std::max(l, best == kUnreachable ? kDeadEnd : best + 1);
  }
}

// the steps of gripper `swing` from node `id` to one target candidate, the
// nearest IK solution per grasp angle; the best estimate of the nodes they
// reach (kUnreachable when none)
int GraspSearch::AddSteps(int id, const Node& node, int swing, Target* t) {
  const GraspCandidate& cand = found_.candidates[t->candidate];
  const Hold& old = node.hold[swing - 1];
  const double moved_by = old.holding ? (cand.p_W - old.p_WG).norm()
                                      : std::numeric_limits<double>::infinity();
  if (moved_by < options_.min_step) return kUnreachable;
  Hold target;
  target.holding = true;
  target.candidate = t->candidate;
  target.member = cand.member;
  target.s = cand.s;
  target.p_WG = cand.p_W;
  // the IK solutions nearest the node's joints first
  std::vector<int> order(t->sols.size());
  for (size_t k = 0; k < order.size(); ++k) order[k] = static_cast<int>(k);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return (t->sols[a].q - node.q).norm() < (t->sols[b].q - node.q).norm();
  });
  int best = kUnreachable;
  std::vector<double> angles_done;
  for (const int k : order) {
    const GraspIkSolution& sol = t->sols[k];
    const bool seen = std::any_of(
        angles_done.begin(), angles_done.end(),
        [&](double a) { return std::abs(WrapAngle(a - sol.angle)) < 1e-6; });
    if (seen) continue;
    target.angle = sol.angle;
    target.flipped = sol.flipped;
    target.X_WG = sol.X_WS;
    if (!GraspValid(node, swing, target, moved_by, t, k)) continue;
    angles_done.push_back(sol.angle);
    Node next;
    next.hold = node.hold;
    next.hold[swing - 1] = target;
    next.q = sol.q;
    next.moved = swing;
    const int to = AddNode(std::move(next));
    best = std::min(best, Estimate(nodes_[to]));
    AddEdge(id, to, swing, 1 + options_.motion_cost * (sol.q - node.q).norm());
  }
  return best;
}

// the grasp itself must be collision-free and its straight approach within
// reach (cheap, before OMPL); near the old grasp the swing gripper may still
// touch the member it leaves, which depends on the node: checked afresh,
// farther away once per base grasp and IK solution k
bool GraspSearch::GraspValid(const Node& node, int swing, const Hold& target,
                             double moved_by, Target* t, int k) {
  const GraspIkSolution& sol = t->sols[k];
  if (moved_by <= options_.motion.contact_zone) {
    const StepRequest r = RequestFor(node, swing, target, sol.q);
    return motion_->ApproachReachable(r) && motion_->Valid(r, sol.q);
  }
  if (t->ok[k] < 0) {
    StepRequest r = RequestFor(node, swing, target, sol.q);
    r.from_member.clear();
    r.q_start = sol.q;
    t->ok[k] = motion_->ApproachReachable(r) && motion_->Valid(r, sol.q);
  }
  return t->ok[k] == 1;
}

void GraspSearch::AddEdge(int from, int to, int swing, double cost) {
  Edge e;
  e.from = from;
  e.to = to;
  e.swing = swing;
  e.cost = cost;
  edges_.push_back(std::move(e));
  nodes_[from].out.push_back(static_cast<int>(edges_.size()) - 1);
  ++stats_.graph_edges;
}

// ---------------------------------------------------------- lazy search --

// the start must be free of contacts, but for each holding gripper's on
// its own member
bool GraspSearch::StartValid(std::string* reason) {
  std::string why;
  const Hold& other = root_.hold[2 - root_base_];
  StepRequest r;
  r.base = root_base_;
  r.X_WB = root_.hold[root_base_ - 1].X_WG;
  r.base_member = truss_.members[root_.hold[root_base_ - 1].member].id;
  r.from_member = other.holding ? truss_.members[other.member].id : "";
  r.target_member = r.base_member;
  r.q_start = root_.q;
  r.q_goal = root_.q;
  if (motion_->Valid(r, root_.q, &why)) return true;
  *reason = "the start configuration is in collision: " + why;
  return false;
}

// the deterministic budget first, the wall clock as a safety net; when
// spent, budget_spent_ says which
bool GraspSearch::OverBudget() {
  if (motion_->validity_checks() >= options_.max_validity_checks) {
    budget_spent_ =
        fmt::format("the search's budget of {} validity checks was spent",
                    options_.max_validity_checks);
  } else if (stats_.expansions >= options_.max_expansions) {
    budget_spent_ =
        fmt::format("the search's budget of {} expansions was spent",
                    options_.max_expansions);
  } else if (Seconds(t0_) > options_.time_limit) {
    budget_spent_ = fmt::format("the time limit of {:g} s was reached",
                                options_.time_limit);
    stats_.time_limit_reached = true;
  } else {
    return false;
  }
  return true;
}

// A* over the graph with unknown edges taken as valid, expanding nodes as
// it reaches them; the path to the goal as edges
GraspSearch::PathSearch GraspSearch::ShortestPath(std::vector<int>* path) {
  std::vector<double> g(nodes_.size(), std::numeric_limits<double>::infinity());
  std::vector<int> via(nodes_.size(), -1);
  std::vector<char> done(nodes_.size(), 0);
  std::priority_queue<Open, std::vector<Open>, OpenAfter> open;
  long long order = 0;
  g[0] = 0;
  const double w = options_.heuristic_weight;
  open.push({w * Estimate(nodes_[0]), 0.0, order++, 0});
  while (!open.empty()) {
    if (OverBudget()) return PathSearch::kOutOfBudget;
    const Open o = open.top();
    open.pop();
    if (done[o.node] || o.g > g[o.node]) continue;
    // the estimate may have risen since the node was queued
    const double f = o.g + w * Estimate(nodes_[o.node]);
    if (f > o.f) {
      open.push({f, o.g, order++, o.node});
      continue;
    }
    done[o.node] = 1;
    if (IsGoal(nodes_[o.node].hold)) {
      path->clear();
      for (int v = o.node; v != 0; v = edges_[via[v]].from)
        path->push_back(via[v]);
      std::reverse(path->begin(), path->end());
      return PathSearch::kFound;
    }
    if (!nodes_[o.node].expanded) Expand(o.node);
    // expansion may add nodes
    if (g.size() < nodes_.size()) {
      g.resize(nodes_.size(), std::numeric_limits<double>::infinity());
      via.resize(nodes_.size(), -1);
      done.resize(nodes_.size(), 0);
    }
    for (const int eid : nodes_[o.node].out) {
      const Edge& e = edges_[eid];
      if (e.status == EdgeStatus::kInvalid || done[e.to]) continue;
      const double ng = o.g + e.cost;
      if (ng < g[e.to]) {
        g[e.to] = ng;
        via[e.to] = eid;
        open.push({ng + w * Estimate(nodes_[e.to]), ng, order++, e.to});
      }
    }
  }
  return PathSearch::kNone;
}

// lazy search: the current shortest path's unknown steps are validated
// (ValidatePath); a failed or deferred step changes the graph and the
// search runs again. True with the path when every step on it is valid;
// false with the reason when no path is left or the budget is spent.
bool GraspSearch::Search(std::vector<int>* path, std::string* stop) {
  while (true) {
    const PathSearch found = ShortestPath(path);
    if (found == PathSearch::kOutOfBudget) {
      *stop = BudgetReason();
      return false;
    }
    if (found == PathSearch::kNone) {
      *stop = NoPlanReason();
      return false;
    }
    const Round round = ValidatePath(*path);
    if (round == Round::kSolved) return true;
    if (round == Round::kOutOfBudget) {
      *stop = BudgetReason();
      return false;
    }
  }
}

// first the straight approaches of all the path's unknown steps (cheap, and
// the search checked only their kinematics: a colliding approach then costs
// no OMPL call on the steps before it), then their motions in order; the
// first failure or deferral ends the round
GraspSearch::Round GraspSearch::ValidatePath(const std::vector<int>& path) {
  for (const int eid : path) {
    Edge& e = edges_[eid];
    if (e.status == EdgeStatus::kValid || e.approach_checked) continue;
    if (OverBudget()) return Round::kOutOfBudget;
    std::string why;
    if (!motion_->ApproachValid(RequestOf(e), &why)) {
      Fail(&e, why);
      return Round::kChanged;
    }
    e.approach_checked = true;
  }
  for (const int eid : path) {
    Edge& e = edges_[eid];
    if (e.status == EdgeStatus::kValid) continue;
    if (OverBudget()) return Round::kOutOfBudget;
    if (!PlanMotion(&e)) return Round::kChanged;
  }
  return Round::kSolved;
}

// one OMPL call for the step of e; true when it found the motion. A first
// call with the small budget that runs out defers the step (it gets dearer,
// and the full budget if the search comes back); any other failure removes
// it.
bool GraspSearch::PlanMotion(Edge* e) {
  const StepRequest r = RequestOf(*e);
  const std::uint32_t seed = static_cast<std::uint32_t>(
      options_.seed * 2654435761ull +
      static_cast<std::uint64_t>(stats_.ompl_calls) * 40503ull + 1);
  const bool first_call =
      !e->deferred && options_.first_call_checks > 0 &&
      options_.first_call_checks < options_.motion.max_checks;
  const StepMotion m =
      motion_->Plan(r, seed, first_call ? options_.first_call_checks : 0);
  ++stats_.ompl_calls;
  stats_.ompl_seconds.push_back(m.ompl_seconds);
  if (m.stopped_by_clock) ++stats_.wall_clock_stops;
  if (!m.found && first_call && m.ompl_exhausted) {
    e->deferred = true;
    e->cost += options_.deferred_cost;
    ++stats_.edges_deferred;
    return false;
  }
  if (!m.found) {
    Fail(e, m.failure);
    return false;
  }
  e->status = EdgeStatus::kValid;
  ++stats_.edges_validated;
  PlanStep& step = e->step;
  step.swing = e->swing;
  step.base = ToGrasp(truss_, nodes_[e->from].hold[r.base - 1], r.base);
  step.target = ToGrasp(truss_, nodes_[e->to].hold[e->swing - 1], e->swing);
  step.t = m.t;
  step.q = m.q;
  step.approach_start = m.approach_start;
  step.ompl_seconds = m.ompl_seconds;
  step.seconds = m.total_seconds;
  step.validity_checks = m.validity_checks;
  return true;
}

// removes the step of e from the graph, and keeps why
void GraspSearch::Fail(Edge* e, const std::string& why) {
  e->status = EdgeStatus::kInvalid;
  ++stats_.edges_failed;
  if (result_.failed_steps.size() < kMaxFailedSteps) {
    result_.failed_steps.push_back(
        fmt::format("swing {} {} -> {}: {}", e->swing,
                    Describe(truss_, nodes_[e->from].hold[e->swing - 1]),
                    Describe(truss_, nodes_[e->to].hold[e->swing - 1]), why));
  }
}

// for the reason when there is no plan: how close the search came
std::string GraspSearch::LastFailure() const {
  std::vector<std::string> ids;
  for (const size_t m : reached_members_) ids.push_back(truss_.members[m].id);
  std::string out = fmt::format(
      "; the grasps reached (members {}) came within {:.3f} m of the goal "
      "({}, {} hops of at most one step away)",
      fmt::join(ids, ", "), closest_d_, Describe(truss_, closest_),
      HopsFrom(closest_) == kUnreachable ? -1 : HopsFrom(closest_));
  if (!result_.failed_steps.empty())
    out += "; last failed step: " + result_.failed_steps.back();
  return out;
}

std::string GraspSearch::BudgetReason() const {
  return fmt::format(
      "no plan: {} after {} expansions ({} steps validated, {} failed){}",
      budget_spent_, stats_.expansions, stats_.edges_validated,
      stats_.edges_failed, LastFailure());
}

std::string GraspSearch::NoPlanReason() const {
  return fmt::format(
      "no plan: every sequence of steps the search could reach failed "
      "({} expansions, {} candidate steps, {} failed in their approach or "
      "motion planning){}",
      stats_.expansions, stats_.graph_edges, stats_.edges_failed,
      LastFailure());
}

}  // namespace climb::planner::internal
