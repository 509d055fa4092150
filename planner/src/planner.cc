#include "planner/planner.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <deque>
#include <limits>
#include <map>
#include <queue>
#include <tuple>

#include "models/check.h"
#include "planner/kinematics.h"

namespace climb::planner {
namespace {

using models::JointVector;
using Clock = std::chrono::steady_clock;

constexpr const char* kScope = "planner";
constexpr int kUnreachable = std::numeric_limits<int>::max();
constexpr size_t kMaxFailedSteps = 20;

double Seconds(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// what one gripper does at a node
struct Hold {
  bool holding{false};
  int candidate{-1};  // −1 for the start grasp
  size_t member{0};
  double s{0};
  double angle{0};
  Eigen::Vector3d p_W{Eigen::Vector3d::Zero()};
};

// a node of the search: both grippers and the robot's configuration
struct Node {
  std::array<Hold, 2> hold;
  Eigen::Isometry3d X_WG1{Eigen::Isometry3d::Identity()};
  JointVector q{JointVector::Zero()};
  int moved{0};  // the gripper the last step moved (0 at the start)
  int parent{-1};
  double g{0};
  PlanStep step;  // from the parent
};

// a candidate step, validated by motion planning when popped
struct Entry {
  double f{0};
  double g{0};
  long long order{0};
  int parent{0};
  int swing{2};
  Hold target;
  JointVector q{JointVector::Zero()};
};
struct EntryAfter {
  bool operator()(const Entry& a, const Entry& b) const {
    if (a.f != b.f) return a.f > b.f;
    if (a.g != b.g) return a.g < b.g;  // deeper first among equals
    return a.order > b.order;
  }
};

using HoldKey = std::tuple<int, long long, long long>;
using NodeKey = std::pair<HoldKey, HoldKey>;

HoldKey KeyOf(const Hold& h) {
  if (!h.holding) return {-1, 0, 0};
  // grasps closer than 1 mm and 1° are the same grasp
  return {static_cast<int>(h.member), std::llround(h.s * 1e3),
          std::llround(WrapAngle(h.angle) * 180 / M_PI) % 360};
}
NodeKey KeyOf(const std::array<Hold, 2>& h) {
  return {KeyOf(h[0]), KeyOf(h[1])};
}

Grasp ToGrasp(const models::Truss& truss, const Hold& h, int gripper) {
  return {gripper, truss.members[h.member].id, h.s, WrapAngle(h.angle)};
}

std::string Describe(const models::Truss& truss, const Hold& h) {
  if (!h.holding) return "free";
  return fmt::format("{}@{:.2f}", truss.members[h.member].id, h.s);
}

}  // namespace

void PlannerOptions::Validate() const {
  grasps.Validate();
  motion.Validate();
  models::RequireField(time_limit > 0 && time_limit <= 3600, kScope,
                       "time_limit", time_limit, "0 < seconds <= 3600");
  models::RequireField(min_step >= 0 && min_step <= 2, kScope, "min_step",
                       min_step, "0 <= metres <= 2");
  models::RequireField(motion_cost >= 0 && motion_cost <= 0.1, kScope,
                       "motion_cost", motion_cost,
                       "0 <= cost per radian <= 0.1 (a step costs 1)");
}

PlanResult PlanClimb(const models::Truss& truss,
                     const sim::RobotPlacement& start,
                     const Eigen::Vector3d& goal, double goal_tolerance,
                     const models::ClimbotParams& params,
                     const PlannerOptions& options) {
  const auto t0 = Clock::now();
  options.Validate();
  models::RequireField(goal_tolerance > 0 && std::isfinite(goal_tolerance),
                       kScope, "goal_tolerance", goal_tolerance,
                       "a positive number of metres");
  PlanResult result;
  PlanStatistics& stats = result.statistics;
  stats.seed = options.seed;
  auto finish = [&](std::string reason) {
    result.reason = std::move(reason);
    stats.total_seconds = Seconds(t0);
    return result;
  };

  // the start: one gripper holds, the robot straight (throws on a bad start)
  const Eigen::Isometry3d X_WG1_start =
      sim::PlacementPose(truss, start, params);
  const size_t start_member = *truss.FindMember(start.member);
  Node root;
  root.X_WG1 = X_WG1_start;
  Hold& h0 = root.hold[start.gripper - 1];
  h0.holding = true;
  h0.member = start_member;
  h0.s = start.s;
  h0.angle = start.angle;
  h0.p_W = truss.members[start_member].PointAt(start.s);

  // grasp candidates and the hop-count heuristic over them
  const GraspCandidates found = FindGraspCandidates(truss, params, options.grasps);
  const std::vector<GraspCandidate>& cands = found.candidates;
  result.members = found.members;
  stats.grasp_candidates = static_cast<int>(cands.size());
  stats.candidates_seconds = Seconds(t0);
  const double reach = params.StraightLength();
  const size_t n = cands.size();
  std::vector<int> hops(n, kUnreachable);
  std::deque<size_t> queue;
  double nearest_goal = std::numeric_limits<double>::infinity();
  std::string nearest_goal_member;
  for (size_t i = 0; i < n; ++i) {
    const double d = (cands[i].p_W - goal).norm();
    if (d < nearest_goal) {
      nearest_goal = d;
      nearest_goal_member = cands[i].member_id;
    }
    if (d <= goal_tolerance) {
      hops[i] = 0;
      queue.push_back(i);
    }
  }
  if (queue.empty()) {
    return finish(fmt::format(
        "goal unreachable from any member: no graspable position within "
        "{:.3f} m of the goal ({:.3f} {:.3f} {:.3f}); the nearest candidate is "
        "{:.3f} m away{}",
        goal_tolerance, goal.x(), goal.y(), goal.z(), nearest_goal,
        nearest_goal_member.empty() ? " (there are none)"
                                    : " on " + nearest_goal_member));
  }
  while (!queue.empty()) {
    const size_t i = queue.front();
    queue.pop_front();
    for (size_t j = 0; j < n; ++j) {
      if (hops[j] == kUnreachable && (cands[i].p_W - cands[j].p_W).norm() <= reach) {
        hops[j] = hops[i] + 1;
        queue.push_back(j);
      }
    }
  }
  auto hops_from = [&](const Hold& h) -> int {
    if (!h.holding) return kUnreachable;
    if (h.candidate >= 0) return hops[h.candidate];
    if ((h.p_W - goal).norm() <= goal_tolerance) return 0;
    int best = kUnreachable;
    for (size_t j = 0; j < n; ++j) {
      if (hops[j] != kUnreachable && (h.p_W - cands[j].p_W).norm() <= reach)
        best = std::min(best, hops[j] + 1);
    }
    return best;
  };
  auto heuristic = [&](const std::array<Hold, 2>& h) {
    return std::min(hops_from(h[0]), hops_from(h[1]));
  };
  if (heuristic(root.hold) == kUnreachable) {
    return finish(fmt::format(
        "goal unreachable from any member: no chain of graspable positions "
        "at most {:.3f} m (the robot's reach) apart links the start on {} to "
        "the goal",
        reach, start.member));
  }
  auto is_goal = [&](const std::array<Hold, 2>& h) {
    for (const Hold& x : h)
      if (x.holding && (x.p_W - goal).norm() <= goal_tolerance) return true;
    return false;
  };

  MotionPlanner motion(truss, params, options.motion);
  auto base_pose = [&](const Node& node, int base) {
    return base == 1 ? node.X_WG1
                     : node.X_WG1 * models::ForwardKinematics(params, node.q);
  };
  auto request_for = [&](const Node& from, int swing, const Hold& target,
                         const JointVector& q_goal) {
    const int base = 3 - swing;
    StepRequest r;
    r.base = base;
    r.X_WB = base_pose(from, base);
    r.base_member = truss.members[from.hold[base - 1].member].id;
    const Hold& old = from.hold[swing - 1];
    r.from_member = old.holding ? truss.members[old.member].id : "";
    r.target_member = truss.members[target.member].id;
    r.q_start = from.q;
    r.q_goal = q_goal;
    return r;
  };

  std::vector<Node> nodes;
  std::map<NodeKey, int> closed;
  std::priority_queue<Entry, std::vector<Entry>, EntryAfter> open;
  long long order = 0;

  // successors of a node: every IK-reachable grasp of every candidate for
  // the gripper that did not move last
  auto expand = [&](int id) {
    ++stats.expansions;
    const Node node = nodes[id];
    for (int swing = 1; swing <= 2; ++swing) {
      const int base = 3 - swing;
      if (swing == node.moved || !node.hold[base - 1].holding) continue;
      const Eigen::Isometry3d X_WB = base_pose(node, base);
      const Hold& old = node.hold[swing - 1];
      for (size_t c = 0; c < n; ++c) {
        const GraspCandidate& cand = cands[c];
        if ((cand.p_W - X_WB.translation()).norm() > reach) continue;
        if (old.holding && (cand.p_W - old.p_W).norm() < options.min_step)
          continue;
        Hold target;
        target.holding = true;
        target.candidate = static_cast<int>(c);
        target.member = cand.member;
        target.s = cand.s;
        target.p_W = cand.p_W;
        const models::Member& m = truss.members[cand.member];
        for (const GraspIkSolution& sol : GraspInverseKinematics(
                 params, base, X_WB, m, cand.s, options.grasps.angle_step)) {
          if (!cand.AngleOpen(sol.angle)) continue;
          target.angle = sol.angle;
          std::array<Hold, 2> next = node.hold;
          next[swing - 1] = target;
          if (closed.count(KeyOf(next))) continue;
          // the grasp itself must be collision-free (cheap, before OMPL)
          if (!motion.Valid(request_for(node, swing, target, sol.q), sol.q))
            continue;
          const int h = heuristic(next);
          if (h == kUnreachable) continue;
          Entry e;
          e.g = node.g + 1 + options.motion_cost * (sol.q - node.q).norm();
          e.f = e.g + h;
          e.order = order++;
          e.parent = id;
          e.swing = swing;
          e.target = target;
          e.q = sol.q;
          open.push(e);
          ++stats.graph_edges;
        }
      }
    }
  };

  // the start must be free of contacts
  {
    std::string why;
    StepRequest r;
    r.base = start.gripper;
    r.X_WB = base_pose(root, start.gripper);
    r.base_member = start.member;
    r.target_member = start.member;
    if (!motion.Valid(r, root.q, &why)) {
      return finish("the start configuration is in collision: " + why);
    }
  }
  nodes.push_back(root);
  closed[KeyOf(root.hold)] = 0;
  stats.graph_nodes = 1;
  int goal_node = is_goal(root.hold) ? 0 : -1;
  if (goal_node < 0) expand(0);
  std::string stop;
  while (goal_node < 0) {
    if (open.empty()) {
      stop = fmt::format(
          "no plan: the search tried every step it could reach ({} "
          "expansions, {} candidate steps, {} failed in motion planning){}",
          stats.expansions, stats.graph_edges, stats.edges_failed,
          result.failed_steps.empty()
              ? ""
              : "; last failed step: " + result.failed_steps.back());
      break;
    }
    if (Seconds(t0) > options.time_limit) {
      stop = fmt::format(
          "no plan: the time limit of {:.1f} s was reached after {} "
          "expansions ({} steps validated, {} failed){}",
          options.time_limit, stats.expansions, stats.edges_validated,
          stats.edges_failed,
          result.failed_steps.empty()
              ? ""
              : "; last failed step: " + result.failed_steps.back());
      break;
    }
    const Entry e = open.top();
    open.pop();
    const Node& parent = nodes[e.parent];
    std::array<Hold, 2> next = parent.hold;
    next[e.swing - 1] = e.target;
    const NodeKey key = KeyOf(next);
    if (closed.count(key)) continue;

    // lazy edge validation: plan the step's motion now
    const StepRequest r = request_for(parent, e.swing, e.target, e.q);
    const std::uint32_t seed = static_cast<std::uint32_t>(
        options.seed * 2654435761ull + static_cast<std::uint64_t>(stats.ompl_calls) * 40503ull + 1);
    const StepMotion m = motion.Plan(r, seed);
    ++stats.ompl_calls;
    stats.ompl_seconds.push_back(m.ompl_seconds);
    if (!m.found) {
      ++stats.edges_failed;
      if (result.failed_steps.size() < kMaxFailedSteps) {
        result.failed_steps.push_back(fmt::format(
            "swing {} {} -> {}: {}", e.swing,
            Describe(truss, parent.hold[e.swing - 1]),
            Describe(truss, e.target), m.failure));
      }
      continue;
    }
    ++stats.edges_validated;
    Node child;
    child.hold = next;
    child.q = e.q;
    child.X_WG1 =
        r.base == 1 ? r.X_WB
                    : r.X_WB * models::ForwardKinematics(params, e.q).inverse();
    child.moved = e.swing;
    child.parent = e.parent;
    child.g = e.g;
    PlanStep& step = child.step;
    step.swing = e.swing;
    step.base = ToGrasp(truss, parent.hold[r.base - 1], r.base);
    step.target = ToGrasp(truss, e.target, e.swing);
    step.t = m.t;
    step.q = m.q;
    step.ompl_seconds = m.ompl_seconds;
    step.seconds = m.total_seconds;
    step.validity_checks = m.validity_checks;
    const int id = static_cast<int>(nodes.size());
    nodes.push_back(std::move(child));
    closed[key] = id;
    ++stats.graph_nodes;
    if (is_goal(next)) {
      goal_node = id;
      break;
    }
    expand(id);
  }
  stats.validity_checks = motion.validity_checks();
  stats.search_seconds = Seconds(t0) - stats.candidates_seconds;
  if (goal_node < 0) return finish(stop);

  // the plan: the start grasp, then each step's target
  std::vector<int> chain;
  for (int id = goal_node; id > 0; id = nodes[id].parent) chain.push_back(id);
  std::reverse(chain.begin(), chain.end());
  result.grasps.push_back(ToGrasp(truss, h0, start.gripper));
  for (int id : chain) {
    result.steps.push_back(nodes[id].step);
    result.grasps.push_back(nodes[id].step.target);
  }
  result.found = true;
  return finish("");
}

}  // namespace climb::planner
