#pragma once

// Plan on a truss model, execute on the true truss: the last two stages of
// `climbsim run`, as a library for the CLI and the tests.

#include <Eigen/Geometry>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "models/climbot.h"
#include "models/truss.h"
#include "planner/planner.h"
#include "sensors/sensor_config.h"
#include "sim/execution.h"
#include "sim/scene.h"
#include "tem/modelling.h"
#include "tem/point_cloud.h"

namespace climb::scenarios {

/// The robot's true start grasp expressed on a truss model.
struct StartMatch {
  bool found{false};
  std::string reason;  // when not found
  /// The model with the matched member oriented like the true one (a ↔ b
  /// swapped when its axis runs the other way, so the gripper's frame, and
  /// with it the meaning of the joint angles, is the same in both).
  models::Truss model;
  models::RobotPlacement placement;  // on the model
  double offset{0};  // true grasp centre to the modelled axis (m)
  double angle{0};   // between the true and the modelled axis (rad)
};

/// Matches `start` (a grasp on `truth`) to the nearest member of `model`:
/// the true grasp centre projected onto the nearest modelled axis, the angle
/// that turns the modelled grasp frame closest to the true one. Not found
/// when no modelled member lies within `max_offset` of the grasp centre.
StartMatch MatchStart(const models::Truss& truth,
                      const models::RobotPlacement& start,
                      const models::Truss& model, double max_offset = 0.05);

/// The linkers of `model` that the robot's body occupies at its true start
/// (straight, as `start` on `truth` places it, matched onto the model by
/// MatchStart) shrunk until they leave it: the robot is there, so the
/// modelled sphere (or box) is larger than the linker. One shrunk below 5 mm
/// is removed. Returns the ids clipped, in the order they were; nothing when
/// the start matches no modelled member.
std::vector<std::string> ClipLinkersAtStart(const models::Truss& truth,
                                            const models::RobotPlacement& start,
                                            const models::ClimbotParams& params,
                                            models::Truss* model);

/// The same at any measured configuration: the linkers of `model` that the
/// robot occupies with gripper 1's grasp frame at X_WG1 and joints q,
/// shrunk clear of it (removed below 5 mm). Returns the ids clipped.
std::vector<std::string> ClipLinkersAt(const Eigen::Isometry3d& X_WG1,
                                       const models::JointVector& q,
                                       const models::ClimbotParams& params,
                                       models::Truss* model);

/// A plan's steps as joint trajectories for sim::ExecuteClimb.
std::vector<sim::ExecutionStep> ExecutionSteps(const planner::PlanResult& plan);

/// Looking before each grasp (the `online` model source): at the start of
/// each step's final approach the swing gripper's camera takes a few frames
/// of the target member around the planned grasp; their points, with the
/// scan's, refit the target member (tem::RefitMemberWeighted, each point
/// weighted by its noise), and the approach is planned again from the
/// measured joints onto the refitted member.
struct LookOptions {
  sensors::HandCamera camera;
  tem::TemOptions tem;  // the refit's tilt limit
  /// The refit's first band around the modelled surface and its iterations
  /// (the band halved each time): wider than TEM's, as a model may be
  /// 30 mm off where few views saw a member, and the close look's points
  /// are precise enough to narrow it to 10 mm by the third.
  double band{0.04};  // m
  int iterations{3};
  /// Initial modelling of what a look shows and the model does not explain
  /// (tem::FindUnmodelledMembers): members missing from the model are added.
  tem::InitialOptions view = tem::InitialOptions::CloseView();
  /// The scan's cloud the model came from (planes removed), or empty, and
  /// the σ of its points: the Kinect's axial σ at 2–3 m is 1.7–2.7 mm, and
  /// mapping adds its own error.
  tem::PointCloud cloud;
  double cloud_sigma{0.003};  // m
  std::uint64_t seed{1};      // of the camera's noise
};

/// What one look did.
struct LookRecord {
  int step{0};         // 1-based
  std::string member;  // the modelled target member
  int frames{0};
  size_t points{0};  // back-projected from the frames (robot pixels out)
  size_t surface_points{0};  // of the refit's last iteration, both sources
  bool refitted{false};
  std::string why;                 // when not refitted
  std::vector<std::string> added;  // members the look found the model lacked
  /// The planned grasp centre (on the modelled axis at the planned s) to the
  /// nearest true axis, before and after the refit (m).
  double offset_before{0};
  double offset_after{0};
  /// The modelled linkers at the ends of the members refitted or added,
  /// measured in the look's and the scan's points (tem::UpdateLinkers):
  /// added, grown, then clipped clear of the robot's measured body.
  std::vector<std::string> linkers_added, linkers_grown, linkers_clipped;
  double seconds{0};  // wall time: rendering, refitting and re-planning
};

/// One view the robot took to find the members its model lacked: from its
/// start, when no climb could be planned on the model, or from where a climb
/// that went as far toward the goal as the model reached got.
struct SearchLookRecord {
  /// 0: from the start, before the plan; else the look step it was taken in
  /// (1-based; StepReplanner::LookFurther)
  int step{0};
  int view{0};                                         // 1-based
  models::JointVector q{models::JointVector::Zero()};  // looked from
  int frames{0};
  size_t points{0};  // back-projected (robot pixels out)
  /// The members all looks so far show and the model lacked, modelled
  /// after this look (a member seen again grows; its id stays).
  std::vector<std::string> added;
  std::string note;   // "" or why it did not look (no motion, a touch)
  double seconds{0};  // wall time: moving, looking, modelling
};

/// A plan made afresh mid-climb, from where both grippers held before a
/// step (StepReplanner::PlanRestTo).
struct RestPlanRecord {
  int step{0};                      // 1-based: the step it was made before
  std::string why;                  // what made the robot re-plan
  bool found{false};                // then it replaced the steps from `step` on
  std::string reason;               // the planner's, when not found
  std::vector<std::string> grasps;  // "m3@0.450", the first the base's
  int steps{0};
  int ompl_calls{0};
  long long validity_checks{0};
  double seconds{0};
};

/// What a grasp that closed told the model (`online`): the member passes
/// through the jaws (tem::AddHeldMember), as the robot knows them from the
/// other gripper's believed pose and its measured joints.
struct WeldRecord {
  int step{0};         // 1-based: the step whose grasp closed
  std::string member;  // the modelled member the gripper holds now
  /// Put on the jaws' axis: added (no modelled member lay on it) or in place
  /// of `replaced`. Neither: the modelled member already ran through the
  /// jaws (within 2 mm and 0.5°) and was kept.
  bool added{false};
  std::vector<std::string> replaced;
  double offset_before{0};  // the jaws' centre to the planned member's axis (m)
  double length{0};         // m, as modelled after
  /// modelled linkers the robot's measured body occupied, shrunk clear of it
  std::vector<std::string> linkers_clipped;
  double seconds{0};  // wall time: modelling the member, clipping linkers
};

/// What a weld hook (StepReplanner::OnWeld) did to the model: the modelled
/// member the gripper holds, and the members merged into it (their ids are
/// gone from the model).
struct WeldFact {
  std::string member;
  std::vector<std::string> merged;
};

/// A grasp that closed, as the robot knows it.
struct ClosedGrasp {
  size_t step{0};  // index of the step whose grasp closed
  int gripper{2};
  /// its jaws' grasp frame as believed: from the other gripper's believed
  /// pose and the measured joints
  Eigen::Isometry3d X_WG{Eigen::Isometry3d::Identity()};
  std::string planned;  // the modelled member the plan meant it to grasp
  /// gripper 1's believed grasp frame and the measured joints: the robot
  Eigen::Isometry3d X_WG1{Eigen::Isometry3d::Identity()};
  models::JointVector q{models::JointVector::Zero()};
};
using WeldHook = std::function<WeldFact(const ClosedGrasp&)>;

/// What a grasp that closed tells `model`: a member of `radius` (what the
/// jaws measure) runs along the jaws' axis. Unless the modelled member
/// `grasp.planned` already does (its axis within 2 mm of the jaws' centre
/// and 0.5° of their direction), it is put there by tem::AddHeldMember on
/// `cloud` (the scan's, planes removed; may be empty), keeping the id
/// `planned` where it takes that member's place. Then the linkers the robot
/// occupies are clipped (ClipLinkersAt). *fact gets the held member and the
/// merged ones.
WeldRecord ModelClosedGrasp(const ClosedGrasp& grasp, double radius,
                            const tem::PointCloud& cloud,
                            const tem::TemOptions& tem,
                            const models::ClimbotParams& params,
                            models::Truss* model, WeldFact* fact);

struct ClimbOptions {
  planner::PlannerOptions planner;
  sim::ExecutionOptions execution;
  sim::SceneOptions scene;        // of the true scene the climb runs in
  double max_start_offset{0.05};  // m, see MatchStart
  /// Re-plan each step's motion on the model just before it runs, from the
  /// measured joints (see StepReplanner). Off: the plan runs open loop.
  bool closed_loop{true};
  /// Look before each grasp (needs closed_loop). Off when empty.
  std::optional<LookOptions> look;
};

/// Closed-loop execution of a plan on a model (an ExecutionOptions::
/// before_step hook). The robot knows only its joints and the model: it
/// dead-reckons where the gripper that closed last lies on the model (the
/// holding gripper's believed pose and the measured joints give the other's
/// pose, which is then centred on the modelled axis of the member it closed
/// on, as the jaws centre the pole), and plans the next step from there: IK
/// to the planned target grasp (the solution nearest the planned one) and a
/// fresh motion (planner::MotionPlanner on the model) from the measured
/// joints. What this corrects is the drift of open-loop execution: each
/// grasp lands a little off along the member and turned around it, and an
/// open-loop plan carries that into every later step. When re-planning
/// fails, the planned step runs unchanged, unless it no longer fits (then
/// the step stops, or with PlanRestTo the rest of the climb is planned
/// afresh).
class StepReplanner {
 public:
  /// `model` and `start` as the plan was made on (StartMatch); keeps
  /// references to `model` and `plan`.
  StepReplanner(const models::Truss& model, const models::RobotPlacement& start,
                const planner::PlanResult& plan,
                const models::ClimbotParams& params,
                const planner::PlannerOptions& options);
  ~StepReplanner();
  StepReplanner(const StepReplanner&) = delete;
  StepReplanner& operator=(const StepReplanner&) = delete;

  /// Also plan the rest of the climb afresh, from where both grippers hold
  /// (planner::PlanClimbFrom on the model toward `goal`), before a step
  /// after the first when that step cannot run as planned or a change of
  /// the model asked for it (ModelChanged): the new plan replaces the steps
  /// still to run. Off until called.
  void PlanRestTo(const Eigen::Vector3d& goal, double tolerance);
  /// After the last step, when the gripper that closed last is not within
  /// PlanRestTo's tolerance of its goal (a plan that went only as far toward
  /// it as the model reached), look further: a look step swings that
  /// gripper out to a view toward the goal (SearchViews, from the other
  /// gripper's hold) and back onto its grasp, and the before_approach hook
  /// looks at the view (IsLookStep). After a look that added members the
  /// rest is planned afresh; at most `max_looks` look steps. Off until
  /// called; needs PlanRestTo.
  void LookFurther(const sensors::HandCamera& camera, int max_looks);
  /// Whether step `index` is a look step of LookFurther's.
  bool IsLookStep(size_t index) const;
  /// What the call after the last step said (where LookFurther stopped).
  const std::string& after_last() const;

  /// The before_step hook: returns "re-planned: ..." or "kept: <why>", and
  /// what planning the rest did. (*steps)[0] is step `index`.
  std::string operator()(size_t index, const sim::World& world,
                         std::vector<sim::ExecutionStep>* steps);
  /// Re-plans the rest of step `index` from the measured joints (the swing
  /// gripper free, at its approach's start) to its target on the model, as
  /// the model now is: "re-planned: ..." or "kept: <why>".
  std::string ReplanApproach(size_t index, const sim::World& world,
                             sim::ExecutionStep* rest);
  /// To be called after the model (the one given to the constructor) was
  /// changed: the motion planner's scene of it is built again. A non-empty
  /// `plan_rest` says why the rest of the climb may now go another way
  /// (members added or merged, a grasp moved): with PlanRestTo, it is
  /// planned afresh before the next step, and the plan is kept if that
  /// finds none.
  void ModelChanged(const std::string& plan_rest = "");
  /// Before each step after the first, tell `hook` of the grasp that closed
  /// at the end of the last (it may change the model: then it calls
  /// ModelChanged), and take the member it returns as held, renaming the
  /// merged members in the steps still to run.
  void OnWeld(WeldHook hook);

  /// Gripper 1's believed grasp frame at joints q during the step under way
  /// (from the holding gripper's believed pose).
  Eigen::Isometry3d BelievedGripper1(const models::JointVector& q) const;

  /// What step `index` means to do: the plan's step, or a re-planned
  /// rest's; nullptr beyond the last.
  const planner::PlanStep* Planned(size_t index) const;
  /// The rest plans made so far, in order.
  const std::vector<RestPlanRecord>& rest_plans() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct ClimbResult {
  /// "success" or "failure".
  std::string outcome;
  /// "" on success; "no plan", "time limit" (the search's wall-clock limit
  /// ended it), or sim::ExecutionResult::failure_kind.
  std::string failure_kind;
  int failed_step{-1};
  std::string failure_member;
  std::string reason;
  StartMatch start;
  planner::PlanResult plan;
  /// The plan goes only as far toward the goal as the model reaches (no
  /// plan reached it, even after the looks from the start); the robot then
  /// looks further from where it gets (StepReplanner::LookFurther).
  bool toward{false};
  std::optional<sim::ExecutionResult> execution;  // when there was a plan
  std::vector<LookRecord> looks;                  // one per look, in order
  /// The looks for missing members before the plan (LookOptions: when the
  /// first plan on the model failed), in order.
  std::vector<SearchLookRecord> searches;
  /// The looks toward the goal from where the climb got (look steps,
  /// StepReplanner::LookFurther), in order.
  std::vector<SearchLookRecord> further;
  /// The plans of the rest made while climbing (closed loop), in order.
  std::vector<RestPlanRecord> rest_plans;
  /// What each grasp that closed told the model (`online`), in order.
  std::vector<WeldRecord> welds;
  double plan_seconds{0};
  double execute_seconds{0};  // wall clock, scene compilation included
};

/// Plans on `model` from the true start matched onto it, then executes the
/// plan in a MuJoCo scene of `truth` with the robot at its true start. The
/// goal and its tolerance are the scenario's. Every failure is a result.
ClimbResult Climb(const models::Truss& truth, const models::Truss& model,
                  const models::RobotPlacement& start,
                  const Eigen::Vector3d& goal, double goal_tolerance,
                  const models::ClimbotParams& params,
                  const ClimbOptions& options);

}  // namespace climb::scenarios
