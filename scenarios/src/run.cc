#include "scenarios/run.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>

#include "look.h"
#include "models/check.h"
#include "models/files.h"
#include "planner/motion.h"
#include "planner/planner.h"
#include "scenarios/climb.h"
#include "scenarios/stages.h"
#include "sensors/dataset.h"
#include "sim/scene.h"
#include "tem/modelling.h"
#include "tem/point_cloud.h"

namespace climb::scenarios {

namespace fs = std::filesystem;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

namespace {

constexpr const char* kScope = "RunOptions";

// How far outside the gripper's 40-80 mm a modelled member's diameter may
// lie for the planner to grasp it (m): twice TEM's radius error on thin
// rungs (~3 mm; a 44 mm top rung seen only from below was modelled 39 mm).
constexpr double kModelDiameterMargin = 0.006;
// The same for the online robot, which measures the member with its hand
// camera before it closes the gripper: it may try a member the scan saw
// too thin. A pole seen from 3 m has its silhouette pixels dropped as
// flying pixels, a Kinect pixel (7 mm there) each side, so its radius
// comes out up to 7 mm small (22 mm top ledgers of scaffold_bay: 14.5–18).
constexpr double kLookingDiameterMargin = 0.014;

// Seconds since the last lap (or construction).
class Laps {
 public:
  double Lap() {
    const auto now = Clock::now();
    const double s = std::chrono::duration<double>(now - last_).count();
    last_ = now;
    return s;
  }
  double Total() const {
    return std::chrono::duration<double>(Clock::now() - start_).count();
  }

 private:
  Clock::time_point start_{Clock::now()};
  Clock::time_point last_{start_};
};

// scene: the true truss with the robot at its start, proved to compile
void WriteScene(const Scenario& sc, const fs::path& dir) {
  const std::string xml = sim::BuildScene(sc.truss, sc.start);
  { const sim::World world(xml, sc.source); }
  models::WriteFileAtomically(dir / "scene.xml", xml);
  models::WriteFileAtomically(dir / "truss.json",
                              models::TrussToJson(sc.truss));
}

// scan: the sensor trajectory in the true scene, as a TUM RGB-D dataset
void Scan(const Scenario& sc, const fs::path& dir, RunObserver& observer,
          RunRecord* record) {
  sensors::ScanOptions scan_options;
  scan_options.sensor = sc.sensor;
  scan_options.seed = sc.seed;
  scan_options.masks = true;  // for robot self-filtering in the map
  // the images estimated poses are registered on
  scan_options.rgb = sc.modelling.mapping.poses == tem::PoseSource::kEstimated;
  observer.OnStageStart("scan");
  Laps laps;
  const ScanOutcome scan = ScanToDataset(
      sc, scan_options, dir / "scan",
      [&](int done, int total) { observer.OnProgress("scan", done, total); });
  const double seconds = laps.Lap();
  record->timings.scan = seconds;
  const ScanStageRecord& r =
      record->stages.scan.emplace(ScanRecordOf(scan, "scan"));
  observer.OnStageEnd("scan", seconds,
                      fmt::format("  scan     {} frames in {:.2f} s ({} see "
                                  "the truss)\n",
                                  r.frames, seconds, r.frames_seeing_truss));
}

// map: the frames fused into one cloud (robot pixels filtered out)
tem::PointCloud Map(const Scenario& sc, const fs::path& dir,
                    RunObserver& observer, RunRecord* record) {
  observer.OnStageStart("map");
  Laps laps;
  const sensors::Dataset dataset = sensors::ReadDataset(dir / "scan");
  tem::MapResult map = MapDataset(
      dataset, sc.modelling.mapping, true,
      [&](int done, int total) { observer.OnProgress("map", done, total); });
  tem::WriteCloud(map.cloud, dir / "cloud.pcd");
  const double seconds = laps.Lap();
  record->timings.map = seconds;
  MapStageRecord& r = record->stages.map.emplace(
      MapRecordOf(map.summary, sc.modelling.mapping, map.surface));
  r.cloud = "cloud.pcd";
  const std::string lost =
      r.tracking_lost > 0 ? fmt::format(" (tracking lost at {} of {} frames)",
                                        r.tracking_lost, r.frames)
                          : "";
  observer.OnStageEnd("map", seconds,
                      fmt::format("  map      {} points in {:.2f} s{}\n",
                                  map.cloud.size(), seconds, lost));
  return std::move(map.cloud);
}

// What the start grasp's closed jaws measure: the true member's axis
// through the grasp centre, its radius from the jaw opening
tem::HeldGrasp HeldGraspOf(const models::Truss& truth,
                           const models::RobotPlacement& start,
                           const models::ClimbotParams& params) {
  const models::Member& m = truth.MemberById(start.member);
  return internal::JawsGrasp(models::GraspFrame(m, start.s, start.angle),
                             m.radius, params);
}

HeldRecord HeldRecordOf(const tem::HeldMemberResult& held) {
  HeldRecord r;
  const models::Member& m = held.members[held.held];
  r.member = m.id;
  r.added = held.added;
  r.replaced = held.replaced;
  r.length = m.Length();
  if (std::isfinite(held.offset_before)) r.offset_before = held.offset_before;
  return r;
}

// the summary line of the held member ("" without one)
std::string HeldSummary(const std::optional<HeldRecord>& held) {
  if (!held) return "";
  const std::string before =
      held->offset_before ? fmt::format("{:.0f} mm", *held->offset_before * 1e3)
                          : std::string("none");
  return fmt::format(
      "  held     {} on the gripper's axis, {:.2f} m long, {} (nearest "
      "modelled axis before: {}); linkers clipped at the start: {}\n",
      held->member, held->length,
      held->added
          ? std::string("added")
          : "in place of " + fmt::format("{}", fmt::join(held->replaced, ", ")),
      before,
      held->linkers_clipped.empty()
          ? std::string("none")
          : fmt::format("{}", fmt::join(held->linkers_clipped, ", ")));
}

// model: initial modelling and TEM, evaluated against the truth; the
// linkers measured in the cloud at the members' ends, the ground from the
// planes removed
models::Truss Model(const Scenario& sc, const tem::PointCloud& cloud,
                    const RunOptions& options, RunObserver& observer,
                    RunRecord* record, tem::PointCloud* surface) {
  observer.OnStageStart("model");
  Laps laps;
  const fs::path dir = options.out_dir / "model";
  fs::create_directories(dir);
  const Modelled m = ModelCloud(cloud, sc.modelling, &sc.truss);
  CloudInfo info;
  info.file = "cloud.pcd";
  info.points = cloud.size();
  WriteModelOutputs(dir, m, sc.modelling, info);
  const bool initial = options.model_source == "initial";
  models::Truss model = sc.truss;
  model.members = initial ? m.initial.members : m.tem.members;
  ModellingRecord& modelling = record->modelling.emplace();
  modelling.quality = QualityOf(initial ? *m.initial_eval : *m.tem_eval);
  if (options.model_source == "online") {
    // the member the robot holds is known from its gripper
    const tem::HeldMemberResult held = tem::AddHeldMember(
        m.initial.cloud, model.members, HeldGraspOf(sc.truss, sc.start, {}),
        sc.modelling.tem, m.initial.normals);
    model.members = held.members;
    modelling.held = HeldRecordOf(held);
    // the model the planner sees, with the held member, against the truth
    modelling.quality = QualityOf(tem::Evaluate(sc.truss, model.members, &cloud,
                                                sc.modelling.evaluation));
  }
  // TEM models members only: the linkers are measured at their ends, in
  // the cloud without its planes
  model.linkers = tem::ModelLinkers(m.initial.cloud, model.members);
  // and where the robot's body is, no linker can be
  if (modelling.held)
    modelling.held->linkers_clipped =
        ClipLinkersAtStart(sc.truss, sc.start, {}, &model);
  const std::optional<double> ground = GroundFromPlanes(m.initial);
  model.ground_height = ground.value_or(sc.truss.ground_height);
  const double seconds = laps.Lap();
  record->timings.model = seconds;

  modelling.ground_height = model.ground_height;
  modelling.ground_from = ground ? "the lowest horizontal plane removed"
                                 : "the true truss (no plane found)";
  record->stages.model =
      ModelStageRecord{"model", QualityOf(*m.initial_eval),
                       QualityOf(*m.tem_eval), ModelTimingsOf(m)};
  observer.OnStageEnd("model", seconds,
                      ModelSummary(m) + HeldSummary(modelling.held));
  *surface = m.initial.cloud;
  return model;
}

// the summary line of what the grasps that closed told the model
std::string WeldSummary(const ClimbResult& climb, double seconds) {
  std::vector<std::string> put, clipped;
  for (const WeldRecord& w : climb.welds) {
    if (w.added || !w.replaced.empty())
      put.push_back(fmt::format("{} at step {} ({:.1f} mm off)", w.member,
                                w.step, w.offset_before * 1e3));
    clipped.insert(clipped.end(), w.linkers_clipped.begin(),
                   w.linkers_clipped.end());
  }
  return fmt::format(
      "  held     {} grasps closed: {} already through the jaws, put on "
      "them: {}; linkers clipped: {}; {:.2f} s\n",
      climb.welds.size(), climb.welds.size() - put.size(),
      put.empty() ? std::string("none")
                  : fmt::format("{}", fmt::join(put, ", ")),
      clipped.empty() ? std::string("none")
                      : fmt::format("{}", fmt::join(clipped, ", ")),
      seconds);
}

SearchLookStepRecord SearchLookStepRecordOf(const SearchLookRecord& r) {
  return {r.view,   std::vector<double>(r.q.data(), r.q.data() + 5),
          r.frames, static_cast<int>(r.points),
          r.added,  r.note,
          r.seconds};
}

PlanRecord PlanRecordOf(const ClimbResult& climb) {
  const planner::PlanStatistics& st = climb.plan.statistics;
  PlanRecord p;
  p.found = climb.plan.found;
  p.reason = climb.plan.reason;
  p.steps = static_cast<int>(climb.plan.steps.size());
  p.grasps = static_cast<int>(climb.plan.grasps.size());
  p.seconds = climb.plan_seconds;
  p.ompl_calls = st.ompl_calls;
  p.graph_nodes = st.graph_nodes;
  p.graph_edges = st.graph_edges;
  p.edges_failed = st.edges_failed;
  p.file = "plan.json";
  for (const SearchLookRecord& r : climb.searches)
    p.searches.push_back(SearchLookStepRecordOf(r));
  return p;
}

ExecutionRecord ExecutionRecordOf(const sim::ExecutionResult& e) {
  ExecutionRecord r;
  r.success = e.success;
  r.steps_executed = static_cast<int>(e.steps.size());
  r.simulated_seconds = e.simulated_seconds;
  r.wall_seconds = e.wall_seconds;
  r.real_time_factor = e.simulated_seconds / std::max(e.wall_seconds, 1e-9);
  r.replan_seconds = e.replan_seconds;
  r.max_tracking_error = e.max_tracking_error;
  r.max_radial_offset = e.max_radial_offset;
  r.goal_distance = e.goal_distance;
  for (const sim::StepRecord& s : e.steps) {
    r.steps.push_back({s.swing, s.member, s.radial_offset, s.angle_offset, s.s,
                       s.simulated_seconds, s.max_tracking_error, s.touches,
                       s.replan, std::nullopt, std::nullopt, std::nullopt,
                       std::nullopt, std::nullopt});
  }
  return r;
}

// the climb's outcome, plan and execution into the record
void RecordClimb(const ClimbResult& climb, RunRecord* record) {
  record->timings.plan = climb.plan_seconds;
  record->timings.execute = climb.execute_seconds;
  record->plan = PlanRecordOf(climb);
  if (climb.execution) {
    record->execution = ExecutionRecordOf(*climb.execution);
    // the looks, each with the step it was made in
    for (const LookRecord& l : climb.looks) {
      const size_t k = static_cast<size_t>(l.step - 1);
      if (k >= record->execution->steps.size()) continue;
      ExecutedStepRecord& step = record->execution->steps[k];
      step.look = LookStepRecord{l.member,
                                 l.frames,
                                 static_cast<int>(l.points),
                                 static_cast<int>(l.surface_points),
                                 l.refitted,
                                 l.why,
                                 l.offset_before,
                                 l.offset_after,
                                 l.seconds,
                                 climb.execution->steps[k].look};
      if (!l.linkers_added.empty() || !l.linkers_grown.empty())
        step.linkers = LinkerChangeRecord{l.linkers_added, l.linkers_grown,
                                          l.linkers_clipped};
    }
    // what each grasp that closed told the model, with its step
    for (const WeldRecord& w : climb.welds) {
      const size_t k = static_cast<size_t>(w.step - 1);
      if (k >= record->execution->steps.size()) continue;
      HeldRecord& held = record->execution->steps[k].held.emplace();
      held.member = w.member;
      held.added = w.added;
      held.replaced = w.replaced;
      held.length = w.length;
      if (std::isfinite(w.offset_before)) held.offset_before = w.offset_before;
      held.linkers_clipped = w.linkers_clipped;
    }
    // the look steps' looks toward the goal, each with its step
    for (const SearchLookRecord& f : climb.further) {
      const size_t k = static_cast<size_t>(f.step - 1);
      if (k < record->execution->steps.size())
        record->execution->steps[k].search = SearchLookStepRecordOf(f);
    }
    // the rest plans, each with the step it was made before
    for (const RestPlanRecord& p : climb.rest_plans) {
      const size_t k = static_cast<size_t>(p.step - 1);
      if (k >= record->execution->steps.size()) continue;
      record->execution->steps[k].rest_plan = RestPlanStepRecord{
          p.why,
          p.found,
          p.reason,
          p.grasps,
          p.steps,
          p.ompl_calls,
          static_cast<int>(std::min<long long>(
              p.validity_checks, std::numeric_limits<int>::max())),
          p.seconds};
    }
  }
  record->outcome = climb.outcome;
  record->failure_reason = climb.reason;
  if (climb.outcome != "success") {
    FailureRecord& f = record->failure.emplace();
    f.kind = climb.failure_kind;
    if (climb.failed_step > 0) f.step = climb.failed_step;
    if (!climb.failure_member.empty()) f.member = climb.failure_member;
    f.reason = climb.reason;
  }
}

// the one-line summaries of planning and execution
// the ids, or "nothing"
std::string IdsOrNothing(const std::vector<std::string>& ids) {
  return ids.empty() ? std::string("nothing")
                     : fmt::format("{}", fmt::join(ids, ", "));
}

void ReportCorrections(const ClimbResult& climb, RunObserver& observer);

// the summary lines of the climb: searches, plan, execution, corrections
void ReportClimb(const ClimbResult& climb, RunObserver& observer) {
  if (!climb.searches.empty()) {
    double seconds = 0;
    for (const SearchLookRecord& r : climb.searches) seconds += r.seconds;
    observer.OnStageEnd(
        "search", seconds,
        fmt::format("  searched {} views toward the goal (no plan on the "
                    "model), added {} in {:.2f} s\n",
                    climb.searches.size(),
                    IdsOrNothing(climb.searches.back().added), seconds));
  }
  if (climb.plan.found) {
    observer.OnStageEnd(
        "plan", climb.plan_seconds,
        fmt::format(
            "  plan     {} steps over {} grasps in {:.2f} s ({} OMPL calls)\n",
            climb.plan.steps.size(), climb.plan.grasps.size(),
            climb.plan_seconds, climb.plan.statistics.ompl_calls));
  }
  if (climb.execution) {
    const sim::ExecutionResult& e = *climb.execution;
    // the steps meant to run: the plan's, or up to the last rest plan
    size_t planned = climb.plan.steps.size();
    for (const RestPlanRecord& p : climb.rest_plans) {
      if (p.found) planned = static_cast<size_t>(p.step - 1 + p.steps);
    }
    observer.OnStageEnd(
        "execute", climb.execute_seconds,
        fmt::format("  execute  {} of {} steps, {:.1f} s simulated in {:.2f} "
                    "s ({:.0f}x real time), grasps within {:.1f} mm of the "
                    "axis\n",
                    e.steps.size(), planned, e.simulated_seconds,
                    e.wall_seconds,
                    e.simulated_seconds / std::max(e.wall_seconds, 1e-9),
                    e.max_radial_offset * 1e3));
  }
  ReportCorrections(climb, observer);
}

// the summary lines of what the robot corrected while it climbed: looks,
// grasps that closed, rest plans
void ReportCorrections(const ClimbResult& climb, RunObserver& observer) {
  if (!climb.looks.empty()) {
    int refitted = 0;
    double before = 0, after = 0, seconds = 0;
    for (const LookRecord& l : climb.looks) {
      refitted += l.refitted;
      before += l.offset_before;
      after += l.offset_after;
      seconds += l.seconds;
    }
    const double n = static_cast<double>(climb.looks.size());
    observer.OnStageEnd(
        "look", seconds,
        fmt::format(
            "  looked   {} times before a grasp, {} refits: the planned "
            "grasps {:.1f} mm from the true axes before, {:.1f} mm "
            "after (mean), {:.2f} s\n",
            climb.looks.size(), refitted, before / n * 1e3, after / n * 1e3,
            seconds));
  }
  if (!climb.further.empty()) {
    double seconds = 0;
    std::vector<std::string> added;
    for (const SearchLookRecord& f : climb.further) {
      seconds += f.seconds;
      added.insert(added.end(), f.added.begin(), f.added.end());
    }
    observer.OnStageEnd(
        "look further", seconds,
        fmt::format("  looked   toward the goal {} times from where the "
                    "climb got, added {} in {:.2f} s\n",
                    climb.further.size(), IdsOrNothing(added), seconds));
  }
  if (!climb.welds.empty()) {
    double seconds = 0;
    for (const WeldRecord& w : climb.welds) seconds += w.seconds;
    observer.OnStageEnd("held", seconds, WeldSummary(climb, seconds));
  }
  if (!climb.rest_plans.empty()) {
    int found = 0;
    double seconds = 0;
    for (const RestPlanRecord& p : climb.rest_plans) {
      found += p.found;
      seconds += p.seconds;
    }
    observer.OnStageEnd(
        "rest plan", seconds,
        fmt::format("  re-planned the rest of the climb {} times ({} found) "
                    "in {:.2f} s\n",
                    climb.rest_plans.size(), found, seconds));
  }
}

// plan on the model, execute on the truth
ClimbResult PlanAndExecute(const Scenario& sc, const models::Truss& model,
                           const RunOptions& options, RunObserver& observer,
                           tem::PointCloud surface) {
  ClimbOptions climb;
  climb.planner.seed = sc.seed;
  // a modelled radius is a measurement: see GraspOptions::diameter_margin
  if (options.model_source != "truth") {
    climb.planner.grasps.diameter_margin = options.model_source == "online"
                                               ? kLookingDiameterMargin
                                               : kModelDiameterMargin;
  }
  climb.planner.time_limit = options.time_limit;
  climb.closed_loop = options.closed_loop;
  if (options.model_source == "online") {
    // the robot looks before each grasp with its hand cameras
    LookOptions& look = climb.look.emplace();
    look.camera = sc.hand_camera;
    look.tem = sc.modelling.tem;
    look.cloud = std::move(surface);
    look.seed = sc.seed;
  }
  if (options.overlay_model && options.model_source != "truth")
    climb.scene.overlay = model.members;
  if (observer.frame_period() > 0) {
    climb.execution.on_frame = [&observer](sim::World& world,
                                           const sim::ExecutionFrame& frame) {
      observer.OnExecutionFrame(world, frame);
    };
    climb.execution.frame_period = observer.frame_period();
  }
  observer.OnStageStart("plan");
  return Climb(sc.truss, model, sc.start, sc.goal.point, sc.goal.tolerance, {},
               climb);
}

}  // namespace

const std::vector<std::string>& ModelSources() {
  static const std::vector<std::string> kSources{"truth", "initial", "tem",
                                                 "online"};
  return kSources;
}

void RunOptions::Validate() const {
  const std::vector<std::string>& sources = ModelSources();
  if (std::find(sources.begin(), sources.end(), model_source) ==
      sources.end()) {
    throw std::invalid_argument(fmt::format(
        "{}.model_source = \"{}\" is not allowed; expected one of {}", kScope,
        model_source, fmt::join(sources, ", ")));
  }
  if (!fs::is_directory(out_dir)) {
    throw std::invalid_argument(fmt::format(
        "{}.out_dir = \"{}\" is not allowed; expected an existing folder",
        kScope, out_dir.string()));
  }
  models::RequireField(time_limit > 0 && time_limit <= 3600, kScope,
                       "time_limit", time_limit, "0 < seconds <= 3600");
}

RunRecord RunScenario(const Scenario& sc, const RunOptions& options,
                      RunObserver* observer) {
  options.Validate();
  RunObserver silent;
  RunObserver& obs = observer ? *observer : silent;
  Laps laps;
  RunRecord record;
  record.scenario = sc.name;
  record.scenario_file = sc.source;
  record.seed = sc.seed;
  record.model_source = options.model_source;
  record.execution_mode = options.closed_loop ? "closed loop" : "open loop";
  record.versions = Versions();
  record.versions["ompl"] = planner::OmplVersion();

  obs.OnStageStart("scene");
  WriteScene(sc, options.out_dir);
  record.timings.scene = laps.Lap();
  obs.OnStageEnd("scene", *record.timings.scene,
                 fmt::format("  scene    {} members, {} linkers\n",
                             sc.truss.members.size(), sc.truss.linkers.size()));

  // the truss model the planner sees
  models::Truss model = sc.truss;
  tem::PointCloud surface;  // the cloud without its planes
  if (options.model_source != "truth") {
    Scan(sc, options.out_dir, obs, &record);
    const tem::PointCloud cloud = Map(sc, options.out_dir, obs, &record);
    model = Model(sc, cloud, options, obs, &record, &surface);
  }
  models::WriteFileAtomically(options.out_dir / "model_truss.json",
                              models::TrussToJson(model));

  const ClimbResult climb =
      PlanAndExecute(sc, model, options, obs, std::move(surface));
  RecordClimb(climb, &record);
  models::WriteFileAtomically(
      options.out_dir / "plan.json",
      PlanFileJson(climb.plan, sc, options.model_source, &climb.start));
  ReportClimb(climb, obs);
  record.timings.total = laps.Total();
  return record;
}

planner::PlanResult PlanOnTruss(const Scenario& sc, const models::Truss& truss,
                                planner::PlannerOptions options,
                                const std::string& truss_name) {
  options.seed = sc.seed;
  options.Validate();
  if (!truss.FindMember(sc.start.member)) {
    planner::PlanResult result;
    result.reason = fmt::format(
        "no plan: the start member '{}' is not in the truss model{}",
        sc.start.member, truss_name.empty() ? "" : " " + truss_name);
    result.statistics.seed = sc.seed;
    return result;
  }
  return planner::PlanClimb(truss, sc.start, sc.goal.point, sc.goal.tolerance,
                            {}, options);
}

std::string PlanFileJson(const planner::PlanResult& result, const Scenario& sc,
                         const std::string& model_source,
                         const StartMatch* start) {
  json plan = json::parse(planner::PlanToJson(result));
  plan["scenario"] = sc.name;
  plan["scenario_file"] = sc.source;
  plan["model_source"] = model_source;
  plan["goal"] = {
      {"point", {sc.goal.point.x(), sc.goal.point.y(), sc.goal.point.z()}},
      {"tolerance", sc.goal.tolerance}};
  json versions = Versions();
  versions["ompl"] = planner::OmplVersion();
  plan["versions"] = versions;
  if (start) {
    plan["start_match"] = {{"found", start->found},
                           {"reason", start->reason},
                           {"member", start->placement.member},
                           {"s", start->placement.s},
                           {"angle", start->placement.angle},
                           {"offset", start->offset},
                           {"axis_angle", start->angle}};
  }
  return plan.dump(2) + "\n";
}

void WriteRunRecord(const fs::path& dir, const RunRecord& record) {
  models::WriteFileAtomically(dir / "report.json", RunRecordToJson(record));
}

}  // namespace climb::scenarios
