#pragma once

#include <Eigen/Geometry>
#include <array>
#include <chrono>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "models/climbot.h"
#include "models/truss.h"
#include "planner/grasps.h"
#include "planner/kinematics.h"
#include "planner/motion.h"
#include "planner/planner.h"
#include "reach.h"
#include "sim/scene.h"

namespace climb::planner::internal {

/// What one gripper does at a node of the search.
struct Hold {
  bool holding{false};
  int candidate{-1};  // −g for a start grasp of gripper g (StartSlot)
  size_t member{0};
  double s{0};
  double angle{0};
  bool flipped{false};  // the jaws' x axis runs b → a (GraspIkSolution)
  Eigen::Vector3d p_WG{Eigen::Vector3d::Zero()};  // the grasp centre
  /// The pose of the gripper's grasp frame G in W, exact (GripperPose, not
  /// the forward kinematics of the steps that led here): every node with
  /// this grasp sees the same base, and the IK residuals of earlier steps
  /// do not add up.
  Eigen::Isometry3d X_WG{Eigen::Isometry3d::Identity()};
};

/// A node of the search graph: both grippers and the robot's configuration
/// (one node per IK branch: the next steps start from this q).
struct Node {
  std::array<Hold, 2> hold;
  models::JointVector q{models::JointVector::Zero()};
  int moved{0};  // the gripper the last step moved (0 at the start)
  int h{0};      // heuristic: steps to the goal (position and orientation)
  bool expanded{false};
  std::vector<int> out;  // edges
};

/// A single step between nodes; its motion is planned only when a shortest
/// path of the search uses it.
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

/// The keys that merge nodes and base grasps (KeyOf, BaseKeyOf in
/// grasp_search.cc): a grasp (member, mm, degrees); a node (both grasps, the
/// joints in nrad, the gripper that moved last); a base grasp (the gripper,
/// the candidate, the jaws, the angle in nrad).
using HoldKey = std::tuple<int, long long, long long>;
using NodeKey = std::tuple<HoldKey, HoldKey, std::array<long long, 5>, int>;
using BaseKey = std::tuple<int, int, bool, long long>;

/// The search behind PlanClimb (see there): grasp candidates and the
/// hop-count heuristic over them, then a lazy A* over nodes (both grippers'
/// grasps and the joints) whose edges are single steps, each planned by
/// MotionPlanner only when a shortest path uses it. One object per search:
/// Run() once.
class GraspSearch {
 public:
  /// Throws std::invalid_argument for bad options, a bad goal tolerance or a
  /// start that does not fit the truss. Keeps references to `truss`,
  /// `start`, `params` and `options`.
  GraspSearch(const models::Truss& truss, const models::RobotPlacement& start,
              const Eigen::Vector3d& goal, double goal_tolerance,
              const models::ClimbotParams& params,
              const PlannerOptions& options);
  /// The same from both grippers holding (PlanClimbFrom); throws for a
  /// start that does not fit the truss. Keeps no reference to `start`.
  GraspSearch(const models::Truss& truss, const HeldStart& start,
              const Eigen::Vector3d& goal, double goal_tolerance,
              const models::ClimbotParams& params,
              const PlannerOptions& options);
  GraspSearch(const GraspSearch&) = delete;
  GraspSearch& operator=(const GraspSearch&) = delete;

  /// The plan, or no plan with its reason.
  PlanResult Run();

 private:
  using Clock = std::chrono::steady_clock;

  // the targets one base grasp can reach: IK solutions per candidate, and
  // whether each grasp is collision-free with its straight approach within
  // reach (checked lazily, once per base grasp: these depend on the base
  // grasp and the target only, not on where the swing gripper comes from)
  struct Target {
    int candidate{0};
    std::vector<GraspIkSolution> sols;
    std::vector<signed char> ok;  // −1 not yet checked, 0 no, 1 yes
  };

  // how a shortest-path search ended, and a round of validation along
  // its path
  enum class PathSearch { kFound, kNone, kOutOfBudget };
  enum class Round { kSolved, kChanged, kOutOfBudget };

  // the problem without its start (throws for bad options or tolerance)
  GraspSearch(const models::Truss& truss, const Eigen::Vector3d& goal,
              double goal_tolerance, const models::ClimbotParams& params,
              const PlannerOptions& options);
  PlanResult Finish(std::string reason);
  Hold StartHold(const models::RobotPlacement& start) const;
  Hold HeldHold(int gripper, const std::string& member,
                const Eigen::Isometry3d& X_WG) const;

  // the heuristic (candidates, links between them, hop counts)
  bool BuildHeuristic(std::string* reason);
  bool SeedGoal(std::string* reason);
  bool MayReachEither(const GraspCandidate* from, const Eigen::Vector3d& p,
                      const Eigen::Vector3d& axis,
                      const GraspCandidate& to) const;
  void LinkCandidates();
  void CountHops();
  int HopsFrom(const Hold& h) const;
  int TurnsFrom(const Hold& h) const;
  bool IsGoal(const std::array<Hold, 2>& h) const;
  int Heuristic(const std::array<Hold, 2>& h, int moved) const;
  int Estimate(const Node& node) const;

  // the graph
  int AddNode(Node node);
  StepRequest RequestFor(const Node& from, int swing, const Hold& target,
                         const models::JointVector& q_goal) const;
  StepRequest RequestOf(const Edge& e) const;
  std::vector<Target> TargetsFor(const Hold& base_hold, int base,
                                 const Eigen::Isometry3d& X_WB) const;
  void Expand(int id);
  void ExpandSwing(int id, const Node& node, int swing);
  int AddSteps(int id, const Node& node, int swing, Target* t);
  bool GraspValid(const Node& node, int swing, const Hold& target,
                  double moved_by, Target* t, int k);
  void AddEdge(int from, int to, int swing, double cost);

  // the lazy search
  bool StartValid(std::string* reason);
  bool OverBudget();
  PathSearch ShortestPath(std::vector<int>* path);
  bool Search(std::vector<int>* path, std::string* stop);
  Round ValidatePath(const std::vector<int>& path);
  bool PlanMotion(Edge* e);
  void Fail(Edge* e, const std::string& why);
  std::string LastFailure() const;
  std::string BudgetReason() const;
  std::string NoPlanReason() const;

  // the problem
  const Clock::time_point t0_;
  const models::Truss& truss_;
  const Eigen::Vector3d goal_;
  const double goal_tolerance_;
  const models::ClimbotParams& params_;
  const PlannerOptions& options_;
  PlanResult result_;
  PlanStatistics& stats_{result_.statistics};
  // the start node; the gripper whose grasp the plan names first when it
  // has no steps (the holding one of a one-gripper start), and whose pose
  // the start's validity check takes as the base
  Node root_;
  int root_base_{1};

  // grasp candidates and the heuristic over them
  GraspCandidates found_;
  ChainReach chain_;
  ChainReach chain_swapped_;
  std::vector<int> hops_;                // position-only hops to the goal
  std::vector<std::vector<int>> links_;  // candidates one step may join
  // the same from each start grasp (slot StartSlot), and its approach axis
  std::array<std::vector<int>, 2> start_links_;
  std::array<Eigen::Vector3d, 2> start_z_{Eigen::Vector3d::Zero(),
                                          Eigen::Vector3d::Zero()};
  std::optional<OrientationHops> turns_;  // hops over orientations too

  // the graph and what the search learned
  std::unique_ptr<MotionPlanner> motion_;
  std::vector<Node> nodes_;
  std::vector<Edge> edges_;
  std::map<NodeKey, int> index_;
  std::map<BaseKey, std::vector<Target>> targets_of_;
  // what the search learned of a base grasp: every step from it leads to
  // a grasp at least this many steps from the goal, plus one (the best
  // successor's estimate when the grasp was expanded); it raises the
  // estimate of every node with that base, so that a region the estimate
  // misjudges is left once it has been tried, not once per configuration
  std::map<BaseKey, int> learned_;

  // which budget was spent (OverBudget) and, for the reason when there is
  // no plan, how close the grasps the search reached came to the goal
  std::string budget_spent_;
  std::set<size_t> reached_members_;
  Hold closest_;
  double closest_d_{std::numeric_limits<double>::infinity()};
};

}  // namespace climb::planner::internal
