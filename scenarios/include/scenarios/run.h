#pragma once

// The closed loop as one library function: scan the true truss, map the
// scan, model the cloud, measure the linkers, plan on the model and execute
// the plan against the true truss. The `run` subcommand, `eval` (through
// `run`) and the tests all go through RunScenario.

#include <filesystem>
#include <string>
#include <string_view>

#include "planner/planner.h"
#include "scenarios/climb.h"
#include "scenarios/run_record.h"
#include "scenarios/scenario.h"
#include "sim/execution.h"
#include "sim/world.h"

namespace climb::scenarios {

/// The truss models a run can plan on, in their order: "truth" (no scan),
/// "initial" (RANSAC cylinders), "tem" (completed members) and "online" (the
/// TEM model corrected by what the robot knows: the member its gripper holds
/// at the start, tem::AddHeldMember).
const std::vector<std::string>& ModelSources();

struct RunOptions {
  /// The truss model the planner sees, one of ModelSources().
  std::string model_source{"tem"};
  /// Where the run's files go (scene.xml, truss.json, scan/, cloud.pcd,
  /// model/, model_truss.json, plan.json); it must exist. The record is
  /// returned, not written: see WriteRunRecord.
  std::filesystem::path out_dir;
  /// Wall-clock safety limit of the planner's search (s); its deterministic
  /// budget of validity checks ends it first.
  double time_limit{60.0};
  /// Re-plan each step on the model from the measured joints just before
  /// it runs; false: execute the plan as planned.
  bool closed_loop{true};
  /// Draw the modelled members translucent in the execution scene (for a
  /// video of the climb; they do not collide).
  bool overlay_model{false};

  /// Throws std::invalid_argument naming the field, value and what is
  /// allowed.
  void Validate() const;
};

/// What a run tells while it goes: progress and per-stage events. Every
/// method has an empty default. A method may throw to stop the run: the
/// exception leaves RunScenario, which has then written nothing more.
class RunObserver {
 public:
  virtual ~RunObserver() = default;
  /// A stage starts: "scene", "scan", "map", "model" or "plan" (planning
  /// and the execution that follows it; OnStageEnd reports them apart, as
  /// "plan", "execute" and, when they happened, "look" (before grasps),
  /// "held" (what the closed grasps told the model) and "rest plan").
  virtual void OnStageStart(std::string_view stage) { (void)stage; }
  /// Frames done within "scan" or "map". Called on a worker thread during
  /// the scan (one call at a time, in frame order).
  virtual void OnProgress(std::string_view stage, int done, int total) {
    (void)stage, (void)done, (void)total;
  }
  /// A stage ended after `seconds` of wall time; `summary` is one or more
  /// lines, each starting with two spaces and ending in a newline.
  virtual void OnStageEnd(std::string_view stage, double seconds,
                          const std::string& summary) {
    (void)stage, (void)seconds, (void)summary;
  }
  /// Simulated seconds between OnExecutionFrame calls; 0: none.
  virtual double frame_period() const { return 0; }
  /// The true scene during execution, every frame_period() simulated s,
  /// with the step under way and what the grippers hold.
  virtual void OnExecutionFrame(sim::World& world,
                                const sim::ExecutionFrame& frame) {
    (void)world, (void)frame;
  }
};

/// Runs the loop on `scenario` (its truss, start, goal, sensor, modelling
/// config and seed) and returns its record, with outcome "success" or
/// "failure" (a failed climb is a result). The planner's OMPL generator is
/// process-wide: call planner::SeedOmpl(seed) once per process before the
/// first run for reproducible plans. Throws std::invalid_argument for bad
/// options, and what the stages throw for bad input (a scene MuJoCo
/// refuses, a camera that cannot render, a file that cannot be written).
RunRecord RunScenario(const Scenario& scenario, const RunOptions& options,
                      RunObserver* observer = nullptr);

/// Plans a climb from the scenario's start to its goal on `truss`, with
/// `options` seeded by the scenario's seed. A truss without the start
/// member gives no plan and says so in the reason (a modelled truss may
/// lack it: a result, not bad input); `truss_name` names the truss there
/// ("" for the scenario's own). Throws std::invalid_argument for bad
/// options.
planner::PlanResult PlanOnTruss(const Scenario& scenario,
                                const models::Truss& truss,
                                planner::PlannerOptions options,
                                const std::string& truss_name);

/// plan.json: the plan (planner::PlanToJson) with the scenario, its goal,
/// the model it was planned on ("truth", "initial", "tem" or a file), the
/// versions and, when the start was matched onto a model, that match.
std::string PlanFileJson(const planner::PlanResult& plan,
                         const Scenario& scenario,
                         const std::string& model_source,
                         const StartMatch* start = nullptr);

/// Writes `record` to dir/report.json (through a temporary name).
void WriteRunRecord(const std::filesystem::path& dir, const RunRecord& record);

}  // namespace climb::scenarios
