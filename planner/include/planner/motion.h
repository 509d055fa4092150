#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "models/climbot.h"
#include "models/truss.h"

namespace climb::planner {

struct MotionOptions {
  /// Straight retreat of the swing gripper out along its approach axis (its
  /// z, away from the member) at the start of a step (m; 0 = none).
  double retreat_distance{0.06};
  /// Straight approach along the target grasp's axis at the end (m).
  double approach_distance{0.06};
  /// The swing gripper may touch the member it leaves or the member it
  /// grasps while its grasp centre is within this distance of that grasp
  /// (m): the last centimetres of the approach, the first of the retreat.
  double contact_zone{0.03};
  /// Spacing of the IK samples on the straight retreat and approach (m).
  double cartesian_step{0.005};
  /// The largest distance any point of the robot may move between two
  /// validity checks (m). 0.02 m is under half the 56 mm a 16 mm finger must
  /// travel through a 40 mm member, so no member is jumped. Motions are
  /// checked every max_point_step of the bound Σ_j lever_j·|δq_j| on the
  /// path length of any robot point, where lever_j bounds the distance of
  /// the geometry that joint j moves from its axis (from the DH lengths and
  /// `gripper_extent`, for the base gripper of the step). A shallow touch
  /// between two checks can still slip through: every planned path is
  /// checked again at max_point_step / recheck_divisor before it is
  /// accepted.
  double max_point_step{0.02};
  int recheck_divisor{4};
  /// Bound on the distance of any robot point from any joint axis (m): the
  /// far gripper is at most d + a2 + a3 ≈ 0.93 m from a T axis, plus ~0.06 m
  /// of fingers. Sets Resolution(), the Euclidean joint step at which a
  /// motion is safe whatever its direction (lever·|δq|₁ ≤ lever·√5·|δq|₂).
  double lever{1.1};
  /// Bound on the distance of any point of a gripper (fingers open, palm,
  /// housing) from its grasp centre (m; the finger tips are 0.076 m away),
  /// and on its distance from the gripper's axis (m; palm corners 0.064 m).
  double gripper_extent{0.10};
  double gripper_radial{0.07};
  /// Time limit of one OMPL call (s), its iteration limit and its budget of
  /// state validity checks. The check budget makes a failure reproducible;
  /// the time limit is a safety net far above what the check budget takes,
  /// under the sanitizers too, so that it binds only on a stalled machine
  /// and the same seed gives the same plan.
  double planning_time{5.0};
  int max_iterations{20000};
  int max_checks{12000};
  /// OMPL planner: rrtconnect (default), rrt, kpiece1, bkpiece1, lbkpiece1,
  /// est, sbl, prm.
  std::string planner{"rrtconnect"};
  /// The longest motion the planner adds to its tree in one go (rad in the
  /// 5-D joint space; 0 = OMPL's default, 20% of the space's extent, here
  /// 2.3 rad). Every such motion is checked at the resolution below, so a
  /// long one that fails wastes its checks; shorter ranges did not help
  /// every scenario (README), so 0 is the default. prm has no range and
  /// ignores it.
  double range{0};
  /// The I joints turn freely, but IK gives them in (−π, π]: OMPL plans
  /// them in that range widened by this margin on each side (rad), so that
  /// a step whose I joint sits near ±π (a straight inchworm step has i = π)
  /// can cross it. The grasp search keeps 0, because a wider space slows
  /// RRTConnect down on every step; re-planning one step from the measured
  /// joints, which may lie just beyond ±π, uses π/2.
  double turn_margin{0};
  /// Validity checks first ask the planner's primitive collision model
  /// (capsules, boxes and spheres around and inside MuJoCo's geoms), which
  /// answers most of them in a fraction of MuJoCo's time and hands the rest
  /// to MuJoCo; the answers are MuJoCo's either way. Off: every check goes
  /// to MuJoCo (the baseline the benchmarks compare with).
  bool primitive_collisions{true};
  /// Shortcut and vertex reduction of the planned path.
  bool simplify{true};
  /// Waypoint timing: joints move at most this fraction of their speed
  /// limit; consecutive waypoints are at least min_dt apart (s).
  double speed_fraction{0.5};
  double min_dt{0.01};

  /// Throws std::invalid_argument naming the field, value and allowed range.
  void Validate() const;
};

/// One step: gripper `base` holds `base_member` at X_WB and stays put; the
/// other gripper (the swing gripper) moves from the joint vector q_start to
/// q_goal, which puts it on `target_member`.
struct StepRequest {
  int base{1};
  Eigen::Isometry3d X_WB{Eigen::Isometry3d::Identity()};
  std::string base_member;
  /// The member the swing gripper holds at q_start ("" when it holds none:
  /// then there is no retreat).
  std::string from_member;
  std::string target_member;
  models::JointVector q_start{models::JointVector::Zero()};
  models::JointVector q_goal{models::JointVector::Zero()};
};

struct StepMotion {
  bool found{false};
  /// Why no motion was found ("" when found).
  std::string failure;
  /// Joint waypoints (i1, t1, t2, t3, i2) from q_start to q_goal and their
  /// times from the step's start (s); linear interpolation between them is
  /// collision-free at the validity resolution.
  std::vector<double> t;
  std::vector<models::JointVector> q;
  /// Index of the waypoint where the straight final approach starts (the
  /// swing gripper approach_distance back from its grasp); −1 when not found.
  int approach_start{-1};
  double ompl_seconds{0};   // the OMPL call (planning + simplification)
  double total_seconds{0};  // the whole step
  int ompl_states{0};       // path states before simplification
  /// OMPL ran out of its budget without a path (rather than the straight
  /// ends, or the re-check, failing): a larger budget might find one.
  bool ompl_exhausted{false};
  /// OMPL's wall-clock limit (MotionOptions::planning_time), not its
  /// deterministic budget, ended the call without a path: on another
  /// machine or load the step might have been found.
  bool stopped_by_clock{false};
  int validity_checks{0};  // configurations checked in this step
};

/// Plans single steps in a MuJoCo scene of the given truss (collision
/// queries only, no dynamics). A configuration is valid when the robot
/// touches neither itself, nor the ground, nor a linker, nor a member --
/// except the base gripper on the base member, and the swing gripper on the
/// member it leaves or the target member while within
/// MotionOptions::contact_zone of that grasp. Not thread-safe.
class MotionPlanner {
 public:
  /// Throws std::invalid_argument for bad options or a truss without
  /// members, sim::MujocoError if the scene does not compile.
  MotionPlanner(const models::Truss& truss, const models::ClimbotParams& params,
                const MotionOptions& options = {});
  ~MotionPlanner();
  MotionPlanner(const MotionPlanner&) = delete;
  MotionPlanner& operator=(const MotionPlanner&) = delete;

  /// Retreat, OMPL in joint space, approach. `seed` seeds this call's
  /// sampler, planner and simplifier, so the result depends only on the
  /// request and the seed (unless the time limit cuts the search).
  /// `max_checks` > 0 replaces MotionOptions::max_checks for this call.
  StepMotion Plan(const StepRequest& request, std::uint32_t seed,
                  int max_checks = 0);

  /// The validity rule above for one configuration of `request`'s step;
  /// when invalid, `why` (if given) names the contact.
  bool Valid(const StepRequest& request, const models::JointVector& q,
             std::string* why = nullptr);
  /// The same rule for many configurations of one step (the step's context
  /// is set up once, as Plan() does).
  std::vector<bool> Valid(const StepRequest& request,
                          const std::vector<models::JointVector>& qs);

  /// Cheap parts of Plan() that the grasp search runs before an edge enters
  /// its graph: the straight retreat of `request` with its collision checks
  /// (it depends only on the start and the swing gripper, so one call serves
  /// every target), and the straight approach's kinematics alone (IK along
  /// the line, no collision checks).
  bool RetreatValid(const StepRequest& request, std::string* why = nullptr);
  bool ApproachReachable(const StepRequest& request);
  /// The straight approach of `request` with its collision checks, as Plan()
  /// checks it: the search runs it on a candidate path's steps before any of
  /// them goes to OMPL.
  bool ApproachValid(const StepRequest& request, std::string* why = nullptr);

  /// The joint-space step (Euclidean, rad) between validity checks.
  double Resolution() const;
  const MotionOptions& options() const;
  /// Configurations checked since construction.
  long long validity_checks() const;
  /// How those checks were answered: by the primitive model (free, or a
  /// certain contact) or by MuJoCo.
  struct CheckCounts {
    long long primitive_free{0};
    long long primitive_contact{0};
    long long mujoco{0};
  };
  CheckCounts check_counts() const;

  /// Runs OMPL's benchmark on the joint-space part of `request`'s step
  /// (between the end of the retreat and the start of the approach) with
  /// each planner of `planners` (names as MotionOptions::planner), `runs`
  /// runs of at most `max_time` s each, and writes OMPL's benchmark log
  /// (readable by ompl_benchmark_statistics) to `log_path`. Returns false
  /// when the straight parts fail (nothing to benchmark).
  bool BenchmarkStep(const StepRequest& request,
                     const std::vector<std::string>& planners, int runs,
                     double max_time, const std::string& experiment,
                     const std::string& log_path);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Seeds OMPL's process-wide generator once (the first call wins; later
/// calls return false), and sets OMPL's log level to warnings. Call before
/// any OMPL object exists (platform-notes).
bool SeedOmpl(std::uint32_t seed);

/// OMPL's version, "major.minor.patch".
std::string OmplVersion();

}  // namespace climb::planner
