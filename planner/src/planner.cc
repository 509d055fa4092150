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
#include <set>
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
// steps added to a grasp's position-only estimate when no route over the
// sampled (5°) orientations reaches the goal: the sampling may have missed
// one, so the grasp stays in the search, behind those with a route
constexpr int kNoTurnPenalty = 2;
// the estimate of a grasp from which the search found no step
constexpr int kDeadEnd = 1000;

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
  bool flipped{false};  // the jaws' x axis runs b → a (GraspIkSolution)
  Eigen::Vector3d p_W{Eigen::Vector3d::Zero()};
  // the grasp frame's pose, exact (GripperPose, not the forward kinematics
  // of the steps that led here): every node with this grasp sees the same
  // base, and the IK residuals of earlier steps do not add up
  Eigen::Isometry3d X_W{Eigen::Isometry3d::Identity()};
};

// a node of the search graph: both grippers and the robot's configuration
// (one node per IK branch: the next steps start from this q)
struct Node {
  std::array<Hold, 2> hold;
  JointVector q{JointVector::Zero()};
  int moved{0};  // the gripper the last step moved (0 at the start)
  int h{0};      // heuristic: steps to the goal (position and orientation)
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
  bool approach_checked{false};  // its straight approach is collision-free
  bool deferred{false};          // a first OMPL call with a small budget failed
  PlanStep step;
};

using HoldKey = std::tuple<int, long long, long long>;
using NodeKey = std::tuple<HoldKey, HoldKey, std::array<long long, 5>, int>;

HoldKey KeyOf(const Hold& h) {
  if (!h.holding) return {-1, 0, 0};
  // grasps closer than 1 mm and 1° are the same grasp
  return {static_cast<int>(h.member), std::llround(h.s * 1e3),
          std::llround(WrapAngle(h.angle) * 180 / M_PI) % 360};
}
// the same configuration (to 1 nrad: round-off) is the same node, if the
// same gripper moved last (that decides which one swings next: without it,
// the first of two such nodes hid the other's successors). Merging nearby
// configurations (it was 1 mrad) made a step that reached a node from
// another path end where that path's IK put the joints, up to microns off
// its own target grasp
NodeKey KeyOf(const std::array<Hold, 2>& h, const JointVector& q, int moved) {
  std::array<long long, 5> k;
  for (int j = 0; j < 5; ++j) k[j] = std::llround(q[j] * 1e9);
  return {KeyOf(h[0]), KeyOf(h[1]), k, moved};
}

Grasp ToGrasp(const models::Truss& truss, const Hold& h, int gripper) {
  return {gripper, truss.members[h.member].id, h.s, WrapAngle(h.angle)};
}

std::string Describe(const models::Truss& truss, const Hold& h) {
  if (!h.holding) return "free";
  return fmt::format("{}@{:.2f}", truss.members[h.member].id, h.s);
}

// The shoulder-to-wrist reach of the I-T-T-T-I chain: the first T axis lies
// d_base along the base grasp's approach axis z (from the pole into the
// robot), the wrist d_swing along the swing grasp's, and their distance is
// |a2 + a3·e^{iθ3}| for the elbow angle θ3 within its limits.
struct ChainReach {
  double d_base{0}, d_swing{0};
  double r_min{0}, r_max{0};
};

ChainReach ChainReachOf(const models::ClimbotParams& p) {
  ChainReach c;
  c.d_base = p.dh[0].d;
  c.d_swing = p.dh[4].d;
  const double a2 = p.dh[1].a, a3 = p.dh[2].a;
  const models::JointLimit& l = p.limits[2];
  const double off = p.dh[2].theta_offset;
  // cos θ3 over the elbow's range: largest nearest 0, smallest farthest
  double lo = l.limited ? l.lower + off : -M_PI;
  double hi = l.limited ? l.upper + off : M_PI;
  lo = std::max(lo, -M_PI);
  hi = std::min(hi, M_PI);
  const double c_max =
      (lo <= 0 && hi >= 0) ? 1.0 : std::max(std::cos(lo), std::cos(hi));
  const double c_min = std::min(std::cos(lo), std::cos(hi));
  c.r_max = std::sqrt(a2 * a2 + a3 * a3 + 2 * a2 * a3 * c_max);
  c.r_min = std::sqrt(std::max(0.0, a2 * a2 + a3 * a3 + 2 * a2 * a3 * c_min));
  return c;
}

// Whether a gripper at candidate `from` (any of its open orientations) could
// reach candidate `to` in one step, by a bound on the chain's geometry alone:
// the shoulder circle around `from` (radius d_base, normal to its member)
// and the wrist circle around `to` must have points whose distance lies in
// [r_min, r_max]. The base angle is sampled every kReachAngleStep and the
// bound widened by the chord d_base·step/2, so the test never rejects a pair
// that IK could join (it is a relaxation: an admissible heuristic and a safe
// pre-filter).
constexpr double kReachAngleStep = M_PI / 36;

bool MayReach(const models::Truss& truss, const ChainReach& c,
              const GraspCandidate* from_cand, const Eigen::Vector3d& p_from,
              const Eigen::Vector3d& axis_from, const GraspCandidate& to) {
  const Eigen::Vector3d d = to.p_W - p_from;
  if (d.norm() > c.d_base + c.d_swing + c.r_max + 1e-9) return false;
  const Eigen::Vector3d n = truss.members[to.member].Direction();
  const Eigen::Vector3d e0 = models::ReferencePerpendicular(axis_from);
  const Eigen::Vector3d e1 = axis_from.cross(e0);
  const double margin = c.d_base * kReachAngleStep / 2 + 1e-9;
  const int k = static_cast<int>(std::lround(2 * M_PI / kReachAngleStep));
  double lo = std::numeric_limits<double>::infinity(), hi = 0;
  for (int i = 0; i < k; ++i) {
    const double a = -M_PI + i * kReachAngleStep;
    // orientations whose nearest bin is open, or next to one (the samples
    // then lie within half a step of every open orientation)
    if (from_cand && !from_cand->AngleOpen(a) &&
        !from_cand->AngleOpen(a - kReachAngleStep) &&
        !from_cand->AngleOpen(a + kReachAngleStep))
      continue;
    // the shoulder, relative to the swing grasp centre
    const Eigen::Vector3d v =
        -d + c.d_base * (std::cos(a) * e0 + std::sin(a) * e1);
    const double h = v.dot(n);
    const double rho = (v - h * n).norm();
    lo = std::min(lo, std::hypot(h, rho - c.d_swing));
    hi = std::max(hi, std::hypot(h, rho + c.d_swing));
  }
  return lo - margin <= c.r_max && hi + margin >= c.r_min;
}

// Hop counts over grasp orientations as well as positions. For the
// I-T-T-T-I chain both approach axes lie in the T-plane, so a base grasp at
// p with approach axis z reaches a grasp at q on another member only with
// the swing approach axis normal to z × (q − p): two angles (opposite) per
// target position, generically. A state is (candidate, angle bin); a step
// joins two states when the swing angle is one of those two, open there,
// and the shoulder-to-wrist distance within the elbow's reach (the T joint
// limits are left out: a relaxation). Sampled at bin centres, so it is an
// estimate, not a bound; the search uses it only as its heuristic.
class OrientationHops {
 public:
  static constexpr int kBins = 72;  // 5°

  OrientationHops(const models::Truss& truss,
                  const std::vector<GraspCandidate>& cands,
                  const std::vector<std::vector<int>>& links,
                  const std::vector<int>& hops, const ChainReach& chain)
      : truss_(truss), cands_(cands), chain_(chain) {
    const size_t n = cands.size();
    hops_.assign(n * kBins, kUnreachable);
    std::deque<int> queue;
    for (size_t c = 0; c < n; ++c) {
      if (hops[c] != 0) continue;
      for (int k = 0; k < kBins; ++k) {
        if (!cands[c].AngleOpen(BinAngle(k))) continue;
        hops_[State(c, k)] = 0;
        queue.push_back(State(c, k));
      }
    }
    // breadth first from the goal's states: the relation is symmetric
    // (coplanar axes, a distance) up to the chain's two ends, which the
    // steps test both ways
    while (!queue.empty()) {
      const int s = queue.front();
      queue.pop_front();
      const size_t c = static_cast<size_t>(s / kBins);
      const Eigen::Vector3d z = Axis(cands[c].member, BinAngle(s % kBins));
      ForEachStep(cands[c].p_W, z, links[c], [&](int next) {
        if (hops_[next] == kUnreachable) {
          hops_[next] = hops_[s] + 1;
          queue.push_back(next);
        }
      });
    }
  }

  // hops from candidate c held at `angle` (the nearest bins: the sampling)
  int From(int c, double angle) const {
    const int k = Bin(angle);
    int best = kUnreachable;
    for (const int d : {-1, 0, 1})
      best = std::min(best, hops_[State(c, (k + d + kBins) % kBins)]);
    return best;
  }
  // hops from a grasp that is no candidate (the start): one more than the
  // best state one step reaches
  int FromPose(const Eigen::Vector3d& p, const Eigen::Vector3d& z,
               const std::vector<int>& near) const {
    int best = kUnreachable;
    ForEachStep(p, z, near, [&](int next) {
      const int c = next / kBins;
      const int h = From(c, BinAngle(next % kBins));
      if (h != kUnreachable) best = std::min(best, h + 1);
    });
    return best;
  }

 private:
  static double BinAngle(int k) { return -M_PI + k * (2 * M_PI / kBins); }
  static int Bin(double angle) {
    const int k = static_cast<int>(
        std::lround((WrapAngle(angle) + M_PI) / (2 * M_PI / kBins)));
    return ((k % kBins) + kBins) % kBins;
  }
  static int State(size_t c, int k) { return static_cast<int>(c) * kBins + k; }
  Eigen::Vector3d Axis(size_t member, double angle) const {
    return models::GraspFrame(truss_.members[member], 0, angle).linear().col(2);
  }
  bool InReach(const Eigen::Vector3d& p, const Eigen::Vector3d& z,
               const Eigen::Vector3d& q, const Eigen::Vector3d& zq) const {
    for (const bool swapped : {false, true}) {
      const double db = swapped ? chain_.d_swing : chain_.d_base;
      const double ds = swapped ? chain_.d_base : chain_.d_swing;
      const double r = ((p + db * z) - (q + ds * zq)).norm();
      if (r >= chain_.r_min - 1e-9 && r <= chain_.r_max + 1e-9) return true;
    }
    return false;
  }
  template <typename F>
  void ForEachStep(const Eigen::Vector3d& p, const Eigen::Vector3d& z,
                   const std::vector<int>& near, F&& f) const {
    for (const int j : near) {
      const GraspCandidate& to = cands_[j];
      const Eigen::Vector3d axis = truss_.members[to.member].Direction();
      const Eigen::Vector3d e0 = models::ReferencePerpendicular(axis);
      const Eigen::Vector3d e1 = axis.cross(e0);
      const Eigen::Vector3d nrm = z.cross(to.p_W - p);
      const double n0 = e0.dot(nrm), n1 = e1.dot(nrm);
      if (std::hypot(n0, n1) <= 1e-9) {
        // the target lies on the base's approach axis: every angle
        for (int k = 0; k < kBins; ++k) {
          const double b = BinAngle(k);
          const Eigen::Vector3d zq = std::cos(b) * e0 + std::sin(b) * e1;
          if (to.AngleOpen(b) && InReach(p, z, to.p_W, zq)) f(State(j, k));
        }
        continue;
      }
      const double a = std::atan2(-n0, n1);
      for (const double b : {a, a + M_PI}) {
        const Eigen::Vector3d zq = std::cos(b) * e0 + std::sin(b) * e1;
        if (to.AngleOpen(b) && InReach(p, z, to.p_W, zq)) f(State(j, Bin(b)));
      }
    }
  }

  const models::Truss& truss_;
  const std::vector<GraspCandidate>& cands_;
  ChainReach chain_;
  std::vector<int> hops_;
};

}  // namespace

void PlannerOptions::Validate() const {
  grasps.Validate();
  motion.Validate();
  models::RequireField(time_limit > 0 && time_limit <= 3600, kScope,
                       "time_limit", time_limit, "0 < seconds <= 3600");
  models::RequireField(max_validity_checks > 0, kScope, "max_validity_checks",
                       static_cast<double>(max_validity_checks), "> 0");
  models::RequireField(max_expansions > 0, kScope, "max_expansions",
                       max_expansions, "> 0");
  models::RequireField(min_step >= 0 && min_step <= 2, kScope, "min_step",
                       min_step, "0 <= metres <= 2");
  models::RequireField(heuristic_weight >= 1 && heuristic_weight <= 100, kScope,
                       "heuristic_weight", heuristic_weight,
                       "1 <= weight <= 100");
  models::RequireField(first_call_checks >= 0, kScope, "first_call_checks",
                       first_call_checks, ">= 0 (0: the motion's max_checks)");
  models::RequireField(deferred_cost >= 0 && deferred_cost <= 100, kScope,
                       "deferred_cost", deferred_cost, "0 <= steps <= 100");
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
  Hold& h0 = root.hold[start.gripper - 1];
  h0.holding = true;
  h0.member = start_member;
  h0.s = start.s;
  h0.angle = start.angle;
  h0.p_W = truss.members[start_member].PointAt(start.s);
  h0.X_W = start.gripper == 1
               ? X_WG1_start
               : X_WG1_start * models::ForwardKinematics(params, root.q);

  // grasp candidates and the hop-count heuristic over them
  const GraspCandidates found =
      FindGraspCandidates(truss, params, options.grasps);
  const std::vector<GraspCandidate>& cands = found.candidates;
  result.members = found.members;
  stats.grasp_candidates = static_cast<int>(cands.size());
  const double reach = params.StraightLength();
  const size_t n = cands.size();
  double nearest_goal = std::numeric_limits<double>::infinity();
  std::string nearest_goal_member;
  std::vector<int> hops(n, kUnreachable);
  std::deque<size_t> queue;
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
    stats.candidates_seconds = Seconds(t0);
    return finish(fmt::format(
        "goal unreachable from any member: no graspable position within "
        "{:.3f} m of the goal ({:.3f} {:.3f} {:.3f}); the nearest candidate is "
        "{:.3f} m away{}",
        goal_tolerance, goal.x(), goal.y(), goal.z(), nearest_goal,
        nearest_goal_member.empty() ? " (there are none)"
                                    : " on " + nearest_goal_member));
  }
  // which candidates one step can join at all (the chain's geometry, both
  // grippers as base): successors are looked for only among these, and the
  // hop count over them bounds the steps to the goal from below
  const ChainReach chain = ChainReachOf(params);
  ChainReach chain_swapped = chain;
  std::swap(chain_swapped.d_base, chain_swapped.d_swing);
  auto may_reach = [&](const GraspCandidate* from, const Eigen::Vector3d& p,
                       const Eigen::Vector3d& axis, const GraspCandidate& to) {
    return MayReach(truss, chain, from, p, axis, to) ||
           (chain.d_base != chain.d_swing &&
            MayReach(truss, chain_swapped, from, p, axis, to));
  };
  std::vector<std::vector<int>> links(n);
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d axis = truss.members[cands[i].member].Direction();
    for (size_t j = 0; j < n; ++j) {
      if (j != i && may_reach(&cands[i], cands[i].p_W, axis, cands[j]))
        links[i].push_back(static_cast<int>(j));
    }
  }
  // hops to the goal over the (symmetric up to the sampling margin) links,
  // walked backwards: hops[i] = 1 + min over j reachable from i
  std::vector<std::vector<int>> reached_from(n);
  for (size_t i = 0; i < n; ++i)
    for (const int j : links[i]) reached_from[j].push_back(static_cast<int>(i));
  while (!queue.empty()) {
    const size_t j = queue.front();
    queue.pop_front();
    for (const int i : reached_from[j]) {
      if (hops[i] == kUnreachable) {
        hops[i] = hops[j] + 1;
        queue.push_back(i);
      }
    }
  }
  const Eigen::Vector3d start_axis = truss.members[start_member].Direction();
  std::vector<int> start_links;
  for (size_t j = 0; j < n; ++j) {
    if (may_reach(nullptr, h0.p_W, start_axis, cands[j]))
      start_links.push_back(static_cast<int>(j));
  }
  const OrientationHops turns(truss, cands, links, hops, chain);
  stats.candidates_seconds = Seconds(t0);
  auto hops_from = [&](const Hold& h) -> int {
    if (!h.holding) return kUnreachable;
    if (h.candidate >= 0) return hops[h.candidate];
    if ((h.p_W - goal).norm() <= goal_tolerance) return 0;
    int best = kUnreachable;
    for (const int j : start_links)
      if (hops[j] != kUnreachable) best = std::min(best, hops[j] + 1);
    return best;
  };
  const Eigen::Vector3d start_z =
      models::GraspFrame(truss.members[start_member], start.s, start.angle)
          .linear()
          .col(2);
  auto turns_from = [&](const Hold& h) -> int {
    if (!h.holding) return kUnreachable;
    if ((h.p_W - goal).norm() <= goal_tolerance) return 0;
    const int by_position = hops_from(h);
    if (by_position == kUnreachable) return kUnreachable;
    const int by_turn = h.candidate >= 0
                            ? turns.From(h.candidate, h.angle)
                            : turns.FromPose(h.p_W, start_z, start_links);
    // no route over the sampled orientations: the position's count, made
    // worse (the sampling may have missed one)
    if (by_turn == kUnreachable) return by_position + kNoTurnPenalty;
    return std::max(by_turn, by_position);
  };
  auto is_goal = [&](const std::array<Hold, 2>& h) {
    for (const Hold& x : h)
      if (x.holding && (x.p_W - goal).norm() <= goal_tolerance) return true;
    return false;
  };
  // steps alternate between the grippers, and the swing gripper lands within
  // one hop of the base: from a node whose next base (the gripper that moved
  // last) is k hops from the goal, at least k steps remain
  auto heuristic = [&](const std::array<Hold, 2>& h, int moved) {
    if (is_goal(h)) return 0;
    if (moved == 0) return std::min(turns_from(h[0]), turns_from(h[1]));
    return turns_from(h[moved - 1]);
  };
  if (heuristic(root.hold, 0) == kUnreachable) {
    return finish(fmt::format(
        "goal unreachable from any member: no chain of graspable positions, "
        "each within one step of the chain's reach (shoulder to wrist "
        "{:.3f}-{:.3f} m, at most {:.3f} m grasp to grasp) of the last, links "
        "the start on {} to the goal",
        chain.r_min, chain.r_max, reach, start.member));
  }

  MotionPlanner motion(truss, params, options.motion);
  auto base_pose = [&](const Node& node, int base) {
    return node.hold[base - 1].X_W;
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
  // what the search learned of a base grasp: every step from it leads to
  // a grasp at least this many steps from the goal, plus one (the
  // best successor's estimate when the grasp was expanded); it raises the
  // estimate of every node with that base, so that a region the estimate
  // misjudges is left once it has been tried, not once per configuration
  using BaseKey = std::tuple<int, int, bool, long long>;
  auto base_key = [](const Hold& h, int base) {
    return BaseKey{base, h.candidate, h.flipped,
                   std::llround(WrapAngle(h.angle) * 1e9)};
  };
  std::map<BaseKey, int> learned;
  auto estimate = [&](const Node& nd) {
    if (nd.moved == 0 || nd.h == 0) return nd.h;
    const Hold& b = nd.hold[nd.moved - 1];
    if (b.candidate < 0) return nd.h;
    const auto it = learned.find(base_key(b, nd.moved));
    return it == learned.end() ? nd.h : std::max(nd.h, it->second);
  };
  // for the reason when there is no plan: how close the grasps the search
  // reached came to the goal
  std::set<size_t> reached_members;
  Hold closest;
  double closest_d = std::numeric_limits<double>::infinity();
  auto add_node = [&](Node node) {
    const NodeKey key = KeyOf(node.hold, node.q, node.moved);
    auto it = index.find(key);
    if (it != index.end()) return it->second;
    const int id = static_cast<int>(nodes.size());
    node.h = heuristic(node.hold, node.moved);
    for (const Hold& x : node.hold) {
      if (x.holding) {
        reached_members.insert(x.member);
        const double d = (x.p_W - goal).norm();
        if (d < closest_d) {
          closest_d = d;
          closest = x;
        }
      }
    }
    nodes.push_back(std::move(node));
    index[key] = id;
    return id;
  };

  // the targets one base grasp can reach: IK solutions per candidate, and
  // whether each grasp is collision-free with its straight approach within
  // reach (checked lazily, once per base grasp: these depend on the base
  // grasp and the target only, not on where the swing gripper comes from)
  struct Target {
    int candidate{0};
    std::vector<GraspIkSolution> sols;
    std::vector<signed char> ok;  // −1 not yet checked, 0 no, 1 yes
  };
  std::map<BaseKey, std::vector<Target>> targets_of;
  auto targets_for = [&](const Hold& base_hold, int base,
                         const Eigen::Isometry3d& X_WB) {
    std::vector<Target> out;
    const std::vector<int>& near =
        base_hold.candidate >= 0 ? links[base_hold.candidate] : start_links;
    for (const int c : near) {
      // a target from which the goal is out of reach cannot be on a plan
      if (hops[c] == kUnreachable) continue;
      Target t;
      t.candidate = c;
      t.sols = GraspInverseKinematics(params, base, X_WB,
                                      truss.members[cands[c].member],
                                      cands[c].s, options.grasps.angle_step);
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
  };

  // successors of a node: for the gripper that did not move last, per
  // reachable candidate and grasp angle the IK solution (branch, jaw
  // orientation) with the least joint motion whose grasp is collision-free
  // and whose straight approach is within reach: one step per target grasp
  // keeps the graph small (the other branches only add longer motions to the
  // same grasp)
  auto expand = [&](int id) {
    ++stats.expansions;
    nodes[id].expanded = true;
    const Node node = nodes[id];
    for (int swing = 1; swing <= 2; ++swing) {
      const int base = 3 - swing;
      const Hold& base_hold = node.hold[base - 1];
      if (swing == node.moved || !base_hold.holding) continue;
      const Eigen::Isometry3d X_WB = base_pose(node, base);
      const Hold& old = node.hold[swing - 1];
      // one straight retreat serves every target of this swing
      {
        Hold any;
        any.member = old.holding ? old.member : base_hold.member;
        if (!motion.RetreatValid(request_for(node, swing, any, node.q)))
          continue;
      }
      std::vector<Target> fresh;
      std::vector<Target>* targets = &fresh;
      if (base_hold.candidate >= 0) {
        const BaseKey key = base_key(base_hold, base);
        auto it = targets_of.find(key);
        if (it == targets_of.end())
          it =
              targets_of.emplace(key, targets_for(base_hold, base, X_WB)).first;
        targets = &it->second;
      } else {
        fresh = targets_for(base_hold, base, X_WB);
      }
      int best = kUnreachable;  // the best successor's estimate
      for (Target& t : *targets) {
        const GraspCandidate& cand = cands[t.candidate];
        const double moved_by = old.holding
                                    ? (cand.p_W - old.p_W).norm()
                                    : std::numeric_limits<double>::infinity();
        if (moved_by < options.min_step) continue;
        Hold target;
        target.holding = true;
        target.candidate = t.candidate;
        target.member = cand.member;
        target.s = cand.s;
        target.p_W = cand.p_W;
        std::vector<int> order(t.sols.size());
        for (size_t k = 0; k < order.size(); ++k)
          order[k] = static_cast<int>(k);
        std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
          return (t.sols[a].q - node.q).norm() < (t.sols[b].q - node.q).norm();
        });
        std::vector<double> angles_done;
        for (const int k : order) {
          const GraspIkSolution& sol = t.sols[k];
          const bool seen = std::any_of(
              angles_done.begin(), angles_done.end(), [&](double a) {
                return std::abs(WrapAngle(a - sol.angle)) < 1e-6;
              });
          if (seen) continue;
          target.angle = sol.angle;
          target.flipped = sol.flipped;
          target.X_W = sol.X_WS;
          // the grasp itself must be collision-free and its straight approach
          // within reach (cheap, before OMPL); near the old grasp the swing
          // gripper may still touch the member it leaves, which depends on
          // the node: checked afresh
          bool ok = false;
          if (moved_by <= options.motion.contact_zone) {
            const StepRequest r = request_for(node, swing, target, sol.q);
            ok = motion.ApproachReachable(r) && motion.Valid(r, sol.q);
          } else {
            if (t.ok[k] < 0) {
              StepRequest r = request_for(node, swing, target, sol.q);
              r.from_member.clear();
              r.q_start = sol.q;
              t.ok[k] = motion.ApproachReachable(r) && motion.Valid(r, sol.q);
            }
            ok = t.ok[k] == 1;
          }
          if (!ok) continue;
          angles_done.push_back(sol.angle);
          Node next;
          next.hold = node.hold;
          next.hold[swing - 1] = target;
          next.q = sol.q;
          next.moved = swing;
          const int to = add_node(std::move(next));
          best = std::min(best, estimate(nodes[to]));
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
      if (base_hold.candidate >= 0) {
        int& l = learned[base_key(base_hold, base)];
        l = std::max(l, best == kUnreachable ? kDeadEnd : best + 1);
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
  // the deterministic budget first, the wall clock as a safety net
  std::string budget_spent;
  auto over_budget = [&] {
    if (motion.validity_checks() >= options.max_validity_checks) {
      budget_spent = fmt::format(
          "the search's budget of {} validity checks "
          "was spent",
          options.max_validity_checks);
    } else if (stats.expansions >= options.max_expansions) {
      budget_spent = fmt::format(
          "the search's budget of {} expansions was "
          "spent",
          options.max_expansions);
    } else if (Seconds(t0) > options.time_limit) {
      budget_spent = fmt::format("the time limit of {:.1f} s was reached",
                                 options.time_limit);
    } else {
      return false;
    }
    return true;
  };
  auto shortest_path = [&](std::vector<int>* path) {
    std::vector<double> g(nodes.size(),
                          std::numeric_limits<double>::infinity());
    std::vector<int> via(nodes.size(), -1);
    std::vector<char> done(nodes.size(), 0);
    std::priority_queue<Open, std::vector<Open>, OpenAfter> open;
    long long order = 0;
    g[0] = 0;
    const double w = options.heuristic_weight;
    open.push({w * estimate(nodes[0]), 0.0, order++, 0});
    while (!open.empty()) {
      if (over_budget()) {
        timed_out = true;
        return false;
      }
      const Open o = open.top();
      open.pop();
      if (done[o.node] || o.g > g[o.node]) continue;
      // the estimate may have risen since the node was queued
      const double f = o.g + w * estimate(nodes[o.node]);
      if (f > o.f) {
        open.push({f, o.g, order++, o.node});
        continue;
      }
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
          open.push({ng + w * estimate(nodes[e.to]), ng, order++, e.to});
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
    std::vector<std::string> ids;
    for (const size_t m : reached_members) ids.push_back(truss.members[m].id);
    std::string out = fmt::format(
        "; the grasps reached (members {}) came within {:.3f} m of the goal "
        "({}, {} hops of at most one step away)",
        fmt::join(ids, ", "), closest_d, Describe(truss, closest),
        hops_from(closest) == kUnreachable ? -1 : hops_from(closest));
    if (!result.failed_steps.empty())
      out += "; last failed step: " + result.failed_steps.back();
    return out;
  };
  auto time_limit_reason = [&] {
    return fmt::format(
        "no plan: {} after {} expansions ({} steps validated, {} failed){}",
        budget_spent, stats.expansions, stats.edges_validated,
        stats.edges_failed, last_failure());
  };

  // lazy search over the current shortest path's unknown steps: first the
  // straight approaches of all of them (cheap, and the search checked only
  // their kinematics: a colliding approach then costs no OMPL call on the
  // steps before it), then their motions in order. A failed step is removed
  // and the search runs again.
  std::vector<int> path;
  std::string stop;
  bool solved = false;
  auto request_of = [&](const Edge& e) {
    return request_for(nodes[e.from], e.swing, nodes[e.to].hold[e.swing - 1],
                       nodes[e.to].q);
  };
  auto fail = [&](Edge* e, const std::string& why) {
    e->status = EdgeStatus::kInvalid;
    ++stats.edges_failed;
    if (result.failed_steps.size() < kMaxFailedSteps) {
      result.failed_steps.push_back(
          fmt::format("swing {} {} -> {}: {}", e->swing,
                      Describe(truss, nodes[e->from].hold[e->swing - 1]),
                      Describe(truss, nodes[e->to].hold[e->swing - 1]), why));
    }
    solved = false;
  };
  while (!solved) {
    if (!shortest_path(&path)) {
      if (timed_out) {
        stop = time_limit_reason();
      } else {
        stop = fmt::format(
            "no plan: every sequence of steps the search could reach failed "
            "({} expansions, {} candidate steps, {} failed in their approach "
            "or "
            "motion planning){}",
            stats.expansions, stats.graph_edges, stats.edges_failed,
            last_failure());
      }
      break;
    }
    solved = true;
    for (const int eid : path) {
      Edge& e = edges[eid];
      if (e.status == EdgeStatus::kValid || e.approach_checked) continue;
      if (over_budget()) {
        timed_out = true;
        break;
      }
      std::string why;
      if (!motion.ApproachValid(request_of(e), &why)) {
        fail(&e, why);
        break;
      }
      e.approach_checked = true;
    }
    for (auto it = path.begin(); solved && !timed_out && it != path.end();
         ++it) {
      Edge& e = edges[*it];
      if (e.status == EdgeStatus::kValid) continue;
      if (over_budget()) {
        timed_out = true;
        break;
      }
      const StepRequest r = request_of(e);
      const std::uint32_t seed = static_cast<std::uint32_t>(
          options.seed * 2654435761ull +
          static_cast<std::uint64_t>(stats.ompl_calls) * 40503ull + 1);
      const bool first_call =
          !e.deferred && options.first_call_checks > 0 &&
          options.first_call_checks < options.motion.max_checks;
      const StepMotion m =
          motion.Plan(r, seed, first_call ? options.first_call_checks : 0);
      ++stats.ompl_calls;
      stats.ompl_seconds.push_back(m.ompl_seconds);
      if (!m.found && first_call && m.ompl_exhausted) {
        e.deferred = true;
        e.cost += options.deferred_cost;
        ++stats.edges_deferred;
        solved = false;
        break;
      }
      if (!m.found) {
        fail(&e, m.failure);
        break;
      }
      e.status = EdgeStatus::kValid;
      ++stats.edges_validated;
      PlanStep& step = e.step;
      step.swing = e.swing;
      step.base = ToGrasp(truss, nodes[e.from].hold[r.base - 1], r.base);
      step.target = ToGrasp(truss, nodes[e.to].hold[e.swing - 1], e.swing);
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
