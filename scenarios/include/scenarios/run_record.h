#pragma once

// RunRecord: the one definition of a run's result, the content of a run's
// report.json and of an eval result file (DIR/runs/<id>.json). `run` writes
// it, `eval` and `report` read it, all through RunRecordToJson and
// ParseRunRecord; scenarios/README.md describes the fields.

#include <cstdint>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace climb::scenarios {

/// The schema version written into every record. A record of another
/// version is refused: raise it when a field changes meaning or type.
/// Version 2: a modelling metric with nothing to measure is null with a
/// reason (version 1 wrote 1 or 0 for it).
inline constexpr int kRunRecordSchemaVersion = 2;

/// How well a truss model matches the truth (tem::Evaluation's ratios and
/// averages). A metric with nothing to measure (recall with no true member
/// visible, precision of a model without members, the errors when nothing
/// was matched) is empty, and null_reasons holds why under the metric's
/// JSON name, e.g. {"recall": "no true member is visible in the cloud ..."}.
/// ParseRunRecord refuses a record whose empty metric has no reason, or
/// whose reason names a metric that has a value.
struct ModelQuality {
  int members{0};  // modelled members
  std::optional<double> recall;
  std::optional<double> precision;
  int split{0};
  int merged{0};
  std::optional<double> mean_relative_length_error;
  std::optional<double> mean_length_error;          // m
  std::optional<double> mean_midpoint_distance;     // m
  std::optional<double> mean_axis_angle;            // rad
  std::optional<double> mean_radius_error;          // m
  std::optional<double> mean_axis_offset;           // m, at the true midpoint
  std::optional<double> max_axis_offset;            // m
  std::map<std::string, std::string> null_reasons;  // metric -> why empty
};

/// The metrics of ModelQuality that may be empty, by their JSON names, in
/// the order of the struct.
using QualityMetric = std::optional<double> ModelQuality::*;
const std::vector<std::pair<std::string, QualityMetric>>& QualityMetrics();

/// The member a gripper holds, put into the model from its jaws
/// (tem::AddHeldMember): at the start, and at every grasp that closed
/// (`online`; scenarios::WeldRecord: then neither added nor replaced says
/// the modelled member already ran through the jaws and was kept).
struct HeldRecord {
  std::string member;                 // its id in the model
  bool added{false};                  // no modelled member lay on its axis
  std::vector<std::string> replaced;  // the modelled members it replaced
  double length{0};                   // m, as modelled
  /// the grasp centre to the nearest axis of the model without it (m); none
  /// for a model without members
  std::optional<double> offset_before;
  /// the modelled linkers the robot's start body occupied, shrunk clear of
  /// it (ClipLinkersAtStart)
  std::vector<std::string> linkers_clipped;
};

/// The model the planner saw, against the truth (none for "truth").
struct ModellingRecord {
  ModelQuality quality;
  std::optional<HeldRecord> held;  // none in records written before it was
  double ground_height{0};         // m, of the model
  std::string ground_from;         // where ground_height came from
};

/// A look for members the model lacked, before the plan
/// (scenarios::SearchLookRecord).
struct SearchLookStepRecord {
  int view{0};
  std::vector<double> q;  // the joints looked from (rad)
  int frames{0};
  int points{0};
  std::vector<std::string> added;  // members the looks so far added
  std::string note;                // "" or why it did not look
  double seconds{0};
};

struct PlanRecord {
  bool found{false};
  /// why there is no plan ("" when found), or what a found plan is when it
  /// goes only as far toward the goal as the model reaches
  std::string reason;
  int steps{0};
  int grasps{0};
  double seconds{0};
  int ompl_calls{0};
  int graph_nodes{0};
  int graph_edges{0};
  int edges_failed{0};
  std::string file;  // plan.json, relative to the run folder
  /// The looks for missing members when the first plan failed (online).
  std::vector<SearchLookStepRecord> searches;
};

/// What looking before a grasp did (scenarios::LookRecord).
struct LookStepRecord {
  std::string member;  // the modelled target
  int frames{0};
  int points{0};          // from the frames
  int surface_points{0};  // that the refit used, the scan's included
  bool refitted{false};
  std::string why;          // when not refitted
  double offset_before{0};  // planned grasp centre to the true axis (m)
  double offset_after{0};
  double seconds{0};
  std::string replan;  // what re-planning the approach did
};

/// What a look did to the modelled linkers (scenarios::LookRecord).
struct LinkerChangeRecord {
  std::vector<std::string> added;
  std::vector<std::string> grown;
  std::vector<std::string> clipped;  // clear of the robot's measured body
};

/// A plan of the rest of the climb made afresh before a step, from where
/// both grippers held (scenarios::RestPlanRecord).
struct RestPlanStepRecord {
  std::string why;  // what made the robot re-plan
  bool found{false};
  std::string reason;               // the planner's, when not found
  std::vector<std::string> grasps;  // "m3@0.450", the first the base's
  int steps{0};
  int ompl_calls{0};
  int validity_checks{0};
  double seconds{0};
};

/// One executed step (sim::StepRecord).
struct ExecutedStepRecord {
  int swing_gripper{2};
  std::string member;       // the true member grasped ("" when missed)
  double radial_offset{0};  // m
  double angle_offset{0};   // rad
  double s{0};              // m along the member from a
  double simulated_seconds{0};
  double max_tracking_error{0};  // rad
  int touches{0};
  std::string replan;  // what closed-loop re-planning did
  /// the look before the final approach (model `online`); none otherwise
  /// and in records written before it was
  std::optional<LookStepRecord> look;
  /// the rest of the climb planned afresh before this step; none otherwise
  /// and in records written before it was
  std::optional<RestPlanStepRecord> rest_plan;
  /// what this step's closed grasp told the model (`online`); none
  /// otherwise and in records written before it was
  std::optional<HeldRecord> held;
  /// what the look changed of the modelled linkers, when it changed any;
  /// none otherwise and in records written before it was
  std::optional<LinkerChangeRecord> linkers;
  /// a look step's look toward the goal (the climb went as far as the model
  /// reached, then looked further); none otherwise and in records written
  /// before it was
  std::optional<SearchLookStepRecord> search;
};

struct ExecutionRecord {
  bool success{false};
  int steps_executed{0};
  double simulated_seconds{0};
  double wall_seconds{0};
  double real_time_factor{0};
  double replan_seconds{0};
  double max_tracking_error{0};  // rad
  double max_radial_offset{0};   // m
  double goal_distance{0};       // m
  std::vector<ExecutedStepRecord> steps;
};

struct FailureRecord {
  /// "no plan", "missed grasp", "collision", ..., or "crash" (eval).
  std::string kind;
  std::optional<int> step;  // 1-based, when the failure is at a step
  std::optional<std::string> member;
  std::string reason;
};

struct ScanStageRecord {
  std::string dataset;  // folder, relative to the run folder
  int frames{0};
  int frames_seeing_truss{0};
  std::uint64_t bytes{0};
  std::vector<std::string> warnings;
};

/// What mapping did (tem::MappingSummary and the options it ran with).
struct MapStageRecord {
  int frames{0};
  std::string poses;   // truth | odometry | estimated
  std::string fusion;  // tsdf | voxel ("voxel" in records before it)
  bool icp{false};
  double leaf{0};  // m
  std::uint64_t points_back_projected{0};
  std::uint64_t points_fused{0};
  std::uint64_t points_kept{0};
  int icp_converged{0};
  double seconds_back_projection{0};
  double seconds_fusion{0};
  double seconds_icp{0};
  double seconds_outliers{0};
  /// Estimated poses (tem::MappingSummary; 0 otherwise and in records
  /// before them): frames where tracking was lost, loop closures kept and
  /// tried, frame-to-model registrations refused, the seconds of
  /// registration, pose graph and refinement.
  int tracking_lost{0};
  int loops_kept{0};
  int loops_tried{0};
  int refinements_refused{0};
  double seconds_tracking{0};
  /// The estimated poses against the true ones, as tem::TrajectoryErrors
  /// defines them: the ATE after Horn's rigid alignment (TUM's
  /// evaluate_ate; records before it hold the unaligned error), the RPE
  /// per second (m) and per metre (m/m), each absent when the trajectory is
  /// too short for it.
  std::optional<double> ate_rmse;  // m
  std::optional<double> ate_max;   // m
  std::optional<double> rpe_per_second;
  std::optional<double> rpe_per_metre;
  /// The cloud's distance to the true surfaces (tem::SurfaceDistances): the
  /// median and 90th percentile over every point (m), and over the points
  /// nearest the truss; absent without a truth.
  std::optional<double> surface_median, surface_p90;
  std::optional<double> truss_surface_median, truss_surface_p90;
  std::string cloud;  // file, relative to the run folder
};

/// Stage timings of the modelling (s).
struct ModelTimings {
  double normals{0};
  double planes{0};
  double cylinders{0};
  double initial_total{0};
  double sliding{0};
  double merging{0};
  double tem_total{0};
};

struct ModelStageRecord {
  std::string dir;  // the model's folder, relative to the run folder
  ModelQuality initial;
  ModelQuality tem;
  ModelTimings timings;
};

struct VideoRecord {
  std::string file;
  int frames{0};
  double fps{0};    // frames per second of the video
  double speed{1};  // simulated seconds per second of the video
  std::string overlay;
};

/// The stages before planning; each is there when it ran.
struct StageRecords {
  std::optional<ScanStageRecord> scan;
  std::optional<MapStageRecord> map;
  std::optional<ModelStageRecord> model;
};

/// Wall-clock seconds per stage; a stage that did not run has none.
struct RunTimings {
  std::optional<double> scene, scan, map, model, plan, execute, total;
};

/// What `eval` adds to a run's record in DIR/runs/<id>.json.
struct EvalRecord {
  std::string run_id;
  double wall_seconds{0};  // of the child process
  std::string log;         // relative to DIR
  // crashed runs only
  std::optional<std::string> work;
  std::optional<int> exit_code;
  std::optional<int> signal;
};

struct RunRecord {
  int schema_version{kRunRecordSchemaVersion};
  std::string scenario;  // name
  std::string scenario_file;
  std::uint64_t seed{0};
  std::string model_source;    // truth | initial | tem
  std::string execution_mode;  // "closed loop" | "open loop" ("" for crash)
  std::map<std::string, std::string> versions;
  /// "success", "failure", or "crash" (a run eval saw die).
  std::string outcome;
  std::string failure_reason;                // "" on success
  std::optional<FailureRecord> failure;      // none on success
  std::optional<PlanRecord> plan;            // none for a crash
  std::optional<ExecutionRecord> execution;  // when there was a plan
  std::optional<ModellingRecord> modelling;  // when a model was made
  StageRecords stages;
  std::optional<VideoRecord> video;
  RunTimings timings;
  std::optional<EvalRecord> eval;
};

/// A record that cannot be read: names the source, the field and why.
class RunRecordError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The record as JSON text (2-space indented, a final newline). Keys are
/// sorted, so equal records give equal bytes.
std::string RunRecordToJson(const RunRecord& record);

/// The stages' records as a record's "stages" object holds them (a stage
/// that did not run is absent).
std::string StageRecordsToJson(const StageRecords& stages);

/// Parses a record written by RunRecordToJson. Throws RunRecordError naming
/// `source` for text that is not JSON, a record of another schema version
/// (or none: records from before versioning) and a missing or mistyped
/// field.
RunRecord ParseRunRecord(const std::string& text, const std::string& source);

/// ParseRunRecord of a file's content; throws RunRecordError naming the file
/// when it cannot be read.
RunRecord ReadRunRecord(const std::string& path);

}  // namespace climb::scenarios
