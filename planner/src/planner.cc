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

// a node of the search graph: both grippers and the robot's configuration
// (one node per IK branch: the next steps start from this q)
struct Node {
  std::array<Hold, 2> hold;
  Eigen::Isometry3d X_WG1{Eigen::Isometry3d::Identity()};
  JointVector q{JointVector::Zero()};
  int moved{0};  // the gripper the last step moved (0 at the start)
  int h{0};      // heuristic: reach-limited hops to the goal
  bool expanded{false};
  std::vector<int> out;  // edges
};

// a single step between nodes; its motion is planned only when a shortest
// path of the search uses it
enum class EdgeStatus : unsigned char { kUnknown, kValid, kInvalid };
struct Edge {
  int from{0};
  int to{0};
  int swing{2};
  double cost{1};
  EdgeStatus status{EdgeStatus::kUnknown};
  PlanStep step;
};

using HoldKey = std::tuple<int, long long, long long>;
using NodeKey = std::tuple<HoldKey, HoldKey, std::array<long long, 5>>;

HoldKey KeyOf(const Hold& h) {
  if (!h.holding) return {-1, 0, 0};
  // grasps closer than 1 mm and 1° are the same grasp
  return {static_cast<int>(h.member), std::llround(h.s * 1e3),
          std::llround(WrapAngle(h.angle) * 180 / M_PI) % 360};
}
// configurations closer than 1 mrad per joint are the same node
NodeKey KeyOf(const std::array<Hold, 2>& h, const JointVector& q) {
  std::array<long long, 5> k;
  for (int j = 0; j < 5; ++j) k[j] = std::llround(q[j] * 1e3);
  return {KeyOf(h[0]), KeyOf(h[1]), k};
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
  models::RequireField(heuristic_weight >= 1 && heuristic_weight <= 100, kScope,
                       "heuristic_weight", heuristic_weight,
                       "1 <= weight <= 100");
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
  const GraspCandidates found =
      FindGraspCandidates(truss, params, options.grasps);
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
      if (hops[j] == kUnreachable &&
          (cands[i].p_W - cands[j].p_W).norm() <= reach) {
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
  std::vector<Edge> edges;
  std::map<NodeKey, int> index;
  auto add_node = [&](Node node) {
    const NodeKey key = KeyOf(node.hold, node.q);
    auto it = index.find(key);
    if (it != index.end()) return it->second;
    const int id = static_cast<int>(nodes.size());
    node.h = heuristic(node.hold);
    nodes.push_back(std::move(node));
    index[key] = id;
    return id;
  };

  // successors of a node: every IK-reachable, collision-free grasp of every
  // candidate for the gripper that did not move last
  auto expand = [&](int id) {
    ++stats.expansions;
    nodes[id].expanded = true;
    const Node node = nodes[id];
    for (int swing = 1; swing <= 2; ++swing) {
      const int base = 3 - swing;
      if (swing == node.moved || !node.hold[base - 1].holding) continue;
      const Eigen::Isometry3d X_WB = base_pose(node, base);
      const Hold& old = node.hold[swing - 1];
      // one straight retreat serves every target of this swing
      {
        Hold any;
        any.member = old.holding ? old.member : node.hold[base - 1].member;
        if (!motion.RetreatValid(request_for(node, swing, any, node.q)))
          continue;
      }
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
        // per grasp angle, the IK solution (branch, jaw orientation) with
        // the least joint motion whose grasp is collision-free: one step per
        // target grasp keeps the graph small (the other branches only add
        // longer motions to the same grasp)
        std::vector<GraspIkSolution> sols = GraspInverseKinematics(
            params, base, X_WB, m, cand.s, options.grasps.angle_step);
        std::stable_sort(
            sols.begin(), sols.end(),
            [&](const GraspIkSolution& a, const GraspIkSolution& b) {
              return (a.q - node.q).norm() < (b.q - node.q).norm();
            });
        std::vector<double> angles_done;
        for (const GraspIkSolution& sol : sols) {
          if (!cand.AngleOpen(sol.angle)) continue;
          const bool seen = std::any_of(
              angles_done.begin(), angles_done.end(), [&](double a) {
                return std::abs(WrapAngle(a - sol.angle)) < 1e-6;
              });
          if (seen) continue;
          target.angle = sol.angle;
          Node next;
          next.hold = node.hold;
          next.hold[swing - 1] = target;
          if (heuristic(next.hold) == kUnreachable) break;
          // the grasp itself must be collision-free and its straight approach
          // within reach (cheap, before OMPL)
          const StepRequest r = request_for(node, swing, target, sol.q);
          if (!motion.Valid(r, sol.q) || !motion.ApproachReachable(r)) continue;
          angles_done.push_back(sol.angle);
          next.q = sol.q;
          next.X_WG1 =
              base == 1
                  ? X_WB
                  : X_WB * models::ForwardKinematics(params, sol.q).inverse();
          next.moved = swing;
          const int to = add_node(std::move(next));
          Edge e;
          e.from = id;
          e.to = to;
          e.swing = swing;
          e.cost = 1 + options.motion_cost * (sol.q - node.q).norm();
          edges.push_back(std::move(e));
          nodes[id].out.push_back(static_cast<int>(edges.size()) - 1);
          ++stats.graph_edges;
        }
      }
    }
  };

  // A* over the graph with unknown edges taken as valid; the path as edges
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
  bool timed_out = false;
  auto shortest_path = [&](std::vector<int>* path) {
    std::vector<double> g(nodes.size(),
                          std::numeric_limits<double>::infinity());
    std::vector<int> via(nodes.size(), -1);
    std::vector<char> done(nodes.size(), 0);
    std::priority_queue<Open, std::vector<Open>, OpenAfter> open;
    long long order = 0;
    g[0] = 0;
    const double w = options.heuristic_weight;
    open.push({w * nodes[0].h, 0.0, order++, 0});
    while (!open.empty()) {
      if (Seconds(t0) > options.time_limit) {
        timed_out = true;
        return false;
      }
      const Open o = open.top();
      open.pop();
      if (done[o.node]) continue;
      done[o.node] = 1;
      if (is_goal(nodes[o.node].hold)) {
        path->clear();
        for (int v = o.node; v != 0; v = edges[via[v]].from)
          path->push_back(via[v]);
        std::reverse(path->begin(), path->end());
        return true;
      }
      if (!nodes[o.node].expanded) expand(o.node);
      // expansion may add nodes
      if (g.size() < nodes.size()) {
        g.resize(nodes.size(), std::numeric_limits<double>::infinity());
        via.resize(nodes.size(), -1);
        done.resize(nodes.size(), 0);
      }
      for (const int eid : nodes[o.node].out) {
        const Edge& e = edges[eid];
        if (e.status == EdgeStatus::kInvalid || done[e.to]) continue;
        const double ng = o.g + e.cost;
        if (ng < g[e.to]) {
          g[e.to] = ng;
          via[e.to] = eid;
          open.push({ng + w * nodes[e.to].h, ng, order++, e.to});
        }
      }
    }
    return false;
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
  add_node(root);

  auto last_failure = [&]() -> std::string {
    return result.failed_steps.empty()
               ? ""
               : "; last failed step: " + result.failed_steps.back();
  };
  auto time_limit_reason = [&] {
    return fmt::format(
        "no plan: the time limit of {:.1f} s was reached after {} expansions "
        "({} steps validated, {} failed){}",
        options.time_limit, stats.expansions, stats.edges_validated,
        stats.edges_failed, last_failure());
  };

  // lazy search: plan the motions of the current shortest path's steps in
  // order; a failed step is removed and the search runs again
  std::vector<int> path;
  std::string stop;
  bool solved = false;
  while (!solved) {
    if (!shortest_path(&path)) {
      if (timed_out) {
        stop = time_limit_reason();
      } else {
        stop = fmt::format(
            "no plan: every sequence of steps the search could reach failed "
            "({} expansions, {} candidate steps, {} failed in motion "
            "planning){}",
            stats.expansions, stats.graph_edges, stats.edges_failed,
            last_failure());
      }
      break;
    }
    solved = true;
    for (const int eid : path) {
      Edge& e = edges[eid];
      if (e.status == EdgeStatus::kValid) continue;
      if (Seconds(t0) > options.time_limit) {
        timed_out = true;
        break;
      }
      const Node& from = nodes[e.from];
      const Node& to = nodes[e.to];
      const StepRequest r =
          request_for(from, e.swing, to.hold[e.swing - 1], to.q);
      const std::uint32_t seed = static_cast<std::uint32_t>(
          options.seed * 2654435761ull +
          static_cast<std::uint64_t>(stats.ompl_calls) * 40503ull + 1);
      const StepMotion m = motion.Plan(r, seed);
      ++stats.ompl_calls;
      stats.ompl_seconds.push_back(m.ompl_seconds);
      if (!m.found) {
        e.status = EdgeStatus::kInvalid;
        ++stats.edges_failed;
        if (result.failed_steps.size() < kMaxFailedSteps) {
          result.failed_steps.push_back(
              fmt::format("swing {} {} -> {}: {}", e.swing,
                          Describe(truss, from.hold[e.swing - 1]),
                          Describe(truss, to.hold[e.swing - 1]), m.failure));
        }
        solved = false;
        break;
      }
      e.status = EdgeStatus::kValid;
      ++stats.edges_validated;
      PlanStep& step = e.step;
      step.swing = e.swing;
      step.base = ToGrasp(truss, from.hold[r.base - 1], r.base);
      step.target = ToGrasp(truss, to.hold[e.swing - 1], e.swing);
      step.t = m.t;
      step.q = m.q;
      step.ompl_seconds = m.ompl_seconds;
      step.seconds = m.total_seconds;
      step.validity_checks = m.validity_checks;
    }
    if (timed_out) {
      stop = time_limit_reason();
      solved = false;
      break;
    }
  }
  stats.graph_nodes = static_cast<int>(nodes.size());
  stats.validity_checks = motion.validity_checks();
  stats.search_seconds = Seconds(t0) - stats.candidates_seconds;
  if (!solved) return finish(stop);

  // the plan: the start grasp, then each step's target
  result.grasps.push_back(ToGrasp(truss, h0, start.gripper));
  for (const int eid : path) {
    result.steps.push_back(edges[eid].step);
    result.grasps.push_back(edges[eid].step.target);
  }
  result.found = true;
  return finish("");
}

}  // namespace climb::planner
