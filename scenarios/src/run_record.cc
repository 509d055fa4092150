#include "scenarios/run_record.h"

#include <fmt/format.h>

#include <algorithm>
#include <cstdint>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

// std::optional as JSON: null when empty
namespace nlohmann {
template <typename T>
struct adl_serializer<std::optional<T>> {
  static void to_json(json& j, const std::optional<T>& o) {
    j = o ? json(*o) : json(nullptr);
  }
  static void from_json(const json& j, std::optional<T>& o) {
    if (j.is_null()) {
      o.reset();
    } else {
      o = j.get<T>();
    }
  }
};
}  // namespace nlohmann

namespace climb::scenarios {

using nlohmann::json;

const std::vector<std::pair<std::string, QualityMetric>>& QualityMetrics() {
  static const std::vector<std::pair<std::string, QualityMetric>> metrics = {
      {"recall", &ModelQuality::recall},
      {"precision", &ModelQuality::precision},
      {"mean_relative_length_error", &ModelQuality::mean_relative_length_error},
      {"mean_length_error", &ModelQuality::mean_length_error},
      {"mean_midpoint_distance", &ModelQuality::mean_midpoint_distance},
      {"mean_axis_angle", &ModelQuality::mean_axis_angle},
      {"mean_radius_error", &ModelQuality::mean_radius_error},
      {"mean_axis_offset", &ModelQuality::mean_axis_offset},
      {"max_axis_offset", &ModelQuality::max_axis_offset}};
  return metrics;
}

// the parts written as they are declared (every key present)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(ModelQuality, members, recall, precision,
                                   split, merged, mean_relative_length_error,
                                   mean_length_error, mean_midpoint_distance,
                                   mean_axis_angle, mean_radius_error,
                                   mean_axis_offset, max_axis_offset,
                                   null_reasons)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(SearchLookStepRecord, view, q, frames,
                                   points, added, note, seconds)
void to_json(json& j, const PlanRecord& p);
void from_json(const json& j, PlanRecord& p);
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(LookStepRecord, member, frames, points,
                                   surface_points, refitted, why, offset_before,
                                   offset_after, seconds, replan)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(LinkerChangeRecord, added, grown, clipped)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(RestPlanStepRecord, why, found, reason,
                                   grasps, steps, ompl_calls, validity_checks,
                                   seconds)
void to_json(json& j, const ExecutedStepRecord& s);
void from_json(const json& j, ExecutedStepRecord& s);
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(ExecutionRecord, success, steps_executed,
                                   simulated_seconds, wall_seconds,
                                   real_time_factor, replan_seconds,
                                   max_tracking_error, max_radial_offset,
                                   goal_distance, steps)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(FailureRecord, kind, step, member, reason)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(HeldRecord, member, added, replaced, length,
                                   offset_before, linkers_clipped)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(ScanStageRecord, dataset, frames,
                                   frames_seeing_truss, bytes, warnings)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(ModelTimings, normals, planes, cylinders,
                                   initial_total, sliding, merging, tem_total)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(ModelStageRecord, dir, initial, tem, timings)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(VideoRecord, file, frames, fps, speed,
                                   overlay)

// ------------------------------------------- the parts laid out by hand --

// the plan, with the looks for missing members when there were any
void to_json(json& j, const PlanRecord& p) {
  j = {{"found", p.found},
       {"reason", p.reason},
       {"steps", p.steps},
       {"grasps", p.grasps},
       {"seconds", p.seconds},
       {"ompl_calls", p.ompl_calls},
       {"graph_nodes", p.graph_nodes},
       {"graph_edges", p.graph_edges},
       {"edges_failed", p.edges_failed},
       {"file", p.file}};
  if (!p.searches.empty()) j["searches"] = p.searches;
}
void from_json(const json& j, PlanRecord& p) {
  j.at("found").get_to(p.found);
  j.at("reason").get_to(p.reason);
  j.at("steps").get_to(p.steps);
  j.at("grasps").get_to(p.grasps);
  j.at("seconds").get_to(p.seconds);
  j.at("ompl_calls").get_to(p.ompl_calls);
  j.at("graph_nodes").get_to(p.graph_nodes);
  j.at("graph_edges").get_to(p.graph_edges);
  j.at("edges_failed").get_to(p.edges_failed);
  j.at("file").get_to(p.file);
  // absent from the records of climbsims before it, and without searches
  if (j.contains("searches")) j.at("searches").get_to(p.searches);
}

// a step, with its look, its rest plan and what its grasp told the model
// when there were any
void to_json(json& j, const ExecutedStepRecord& s) {
  j = {{"swing_gripper", s.swing_gripper},
       {"member", s.member},
       {"radial_offset", s.radial_offset},
       {"angle_offset", s.angle_offset},
       {"s", s.s},
       {"simulated_seconds", s.simulated_seconds},
       {"max_tracking_error", s.max_tracking_error},
       {"touches", s.touches},
       {"replan", s.replan}};
  if (s.look) j["look"] = *s.look;
  if (s.rest_plan) j["rest_plan"] = *s.rest_plan;
  if (s.held) j["held"] = *s.held;
  if (s.linkers) j["linkers"] = *s.linkers;
  if (s.search) j["search"] = *s.search;
}
void from_json(const json& j, ExecutedStepRecord& s) {
  j.at("swing_gripper").get_to(s.swing_gripper);
  j.at("member").get_to(s.member);
  j.at("radial_offset").get_to(s.radial_offset);
  j.at("angle_offset").get_to(s.angle_offset);
  j.at("s").get_to(s.s);
  j.at("simulated_seconds").get_to(s.simulated_seconds);
  j.at("max_tracking_error").get_to(s.max_tracking_error);
  j.at("touches").get_to(s.touches);
  j.at("replan").get_to(s.replan);
  // absent from the records of climbsims before it, and without a look
  if (j.contains("look")) j.at("look").get_to(s.look.emplace());
  if (j.contains("rest_plan")) j.at("rest_plan").get_to(s.rest_plan.emplace());
  if (j.contains("held")) j.at("held").get_to(s.held.emplace());
  if (j.contains("linkers")) j.at("linkers").get_to(s.linkers.emplace());
  if (j.contains("search")) j.at("search").get_to(s.search.emplace());
}

// the model's quality and its ground in one object
void to_json(json& j, const ModellingRecord& m) {
  j = m.quality;
  j["ground_height"] = m.ground_height;
  j["ground_from"] = m.ground_from;
  j["held"] = m.held;
}
void from_json(const json& j, ModellingRecord& m) {
  j.get_to(m.quality);
  j.at("ground_height").get_to(m.ground_height);
  j.at("ground_from").get_to(m.ground_from);
  // absent from the records of climbsims before it
  if (j.contains("held")) j.at("held").get_to(m.held);
}

namespace {

// an optional value: written when present, read when present and not null
template <typename T>
void Put(json& j, const char* key, const std::optional<T>& v) {
  if (v) j[key] = *v;
}
template <typename T>
void Get(const json& j, const char* key, std::optional<T>* v) {
  const auto it = j.find(key);
  if (it == j.end() || it->is_null()) {
    v->reset();
  } else {
    *v = it->template get<T>();
  }
}

}  // namespace

// the mapping's timings grouped under "seconds"
void to_json(json& j, const MapStageRecord& m) {
  j = {{"frames", m.frames},
       {"poses", m.poses},
       {"fusion", m.fusion},
       {"icp", m.icp},
       {"leaf", m.leaf},
       {"points_back_projected", m.points_back_projected},
       {"points_fused", m.points_fused},
       {"points_kept", m.points_kept},
       {"icp_converged", m.icp_converged},
       {"tracking_lost", m.tracking_lost},
       {"loops_kept", m.loops_kept},
       {"loops_tried", m.loops_tried},
       {"refinements_refused", m.refinements_refused},
       {"seconds",
        {{"back_projection", m.seconds_back_projection},
         {"fusion", m.seconds_fusion},
         {"icp", m.seconds_icp},
         {"tracking", m.seconds_tracking},
         {"outliers", m.seconds_outliers}}},
       {"ate_rmse", m.ate_rmse},
       {"ate_max", m.ate_max},
       {"rpe_per_second", m.rpe_per_second},
       {"rpe_per_metre", m.rpe_per_metre},
       {"surface_median", m.surface_median},
       {"surface_p90", m.surface_p90},
       {"truss_surface_median", m.truss_surface_median},
       {"truss_surface_p90", m.truss_surface_p90},
       {"cloud", m.cloud}};
}
void from_json(const json& j, MapStageRecord& m) {
  j.at("frames").get_to(m.frames);
  j.at("poses").get_to(m.poses);
  j.at("icp").get_to(m.icp);
  j.at("leaf").get_to(m.leaf);
  j.at("points_back_projected").get_to(m.points_back_projected);
  j.at("points_fused").get_to(m.points_fused);
  j.at("points_kept").get_to(m.points_kept);
  j.at("icp_converged").get_to(m.icp_converged);
  const json& s = j.at("seconds");
  s.at("back_projection").get_to(m.seconds_back_projection);
  s.at("fusion").get_to(m.seconds_fusion);
  s.at("icp").get_to(m.seconds_icp);
  s.at("outliers").get_to(m.seconds_outliers);
  j.at("ate_rmse").get_to(m.ate_rmse);
  j.at("ate_max").get_to(m.ate_max);
  j.at("cloud").get_to(m.cloud);
  // absent from the records of climbsims before them
  m.fusion = j.value("fusion", std::string("voxel"));
  m.tracking_lost = j.value("tracking_lost", 0);
  m.loops_kept = j.value("loops_kept", 0);
  m.loops_tried = j.value("loops_tried", 0);
  m.refinements_refused = j.value("refinements_refused", 0);
  m.seconds_tracking = s.value("tracking", 0.0);
  Get(j, "rpe_per_second", &m.rpe_per_second);
  Get(j, "rpe_per_metre", &m.rpe_per_metre);
  Get(j, "surface_median", &m.surface_median);
  Get(j, "surface_p90", &m.surface_p90);
  Get(j, "truss_surface_median", &m.truss_surface_median);
  Get(j, "truss_surface_p90", &m.truss_surface_p90);
}

namespace {

json TimingsJson(const RunTimings& t) {
  json j = json::object();
  Put(j, "scene", t.scene);
  Put(j, "scan", t.scan);
  Put(j, "map", t.map);
  Put(j, "model", t.model);
  Put(j, "plan", t.plan);
  Put(j, "execute", t.execute);
  Put(j, "total", t.total);
  return j;
}

RunTimings TimingsFrom(const json& j) {
  RunTimings t;
  Get(j, "scene", &t.scene);
  Get(j, "scan", &t.scan);
  Get(j, "map", &t.map);
  Get(j, "model", &t.model);
  Get(j, "plan", &t.plan);
  Get(j, "execute", &t.execute);
  Get(j, "total", &t.total);
  return t;
}

json StagesJson(const StageRecords& s) {
  json j = json::object();
  Put(j, "scan", s.scan);
  Put(j, "map", s.map);
  Put(j, "model", s.model);
  return j;
}

StageRecords StagesFrom(const json& j) {
  StageRecords s;
  Get(j, "scan", &s.scan);
  Get(j, "map", &s.map);
  Get(j, "model", &s.model);
  return s;
}

// eval's fields sit at the top level of a result file, next to the run's
void PutEval(json& j, const EvalRecord& e) {
  j["run_id"] = e.run_id;
  j["wall_seconds"] = e.wall_seconds;
  j["log"] = e.log;
  Put(j, "work", e.work);
  Put(j, "exit_code", e.exit_code);
  Put(j, "signal", e.signal);
}

std::optional<EvalRecord> EvalFrom(const json& j) {
  if (!j.contains("run_id")) return std::nullopt;
  EvalRecord e;
  j.at("run_id").get_to(e.run_id);
  j.at("wall_seconds").get_to(e.wall_seconds);
  j.at("log").get_to(e.log);
  Get(j, "work", &e.work);
  Get(j, "exit_code", &e.exit_code);
  Get(j, "signal", &e.signal);
  return e;
}

// The path of the first field of `given` whose JSON type differs from the
// one in `shape` (a record with every part present); "" when none does.
// nlohmann's type errors do not name the field, so the reader looks it up.
std::string FirstMismatch(const json& shape, const json& given,
                          const std::string& path) {
  if (shape.is_null()) return "";  // optional: any type is checked later
  const auto kind = [](const json& v) {
    return v.is_number() ? std::string("number") : std::string(v.type_name());
  };
  if (kind(shape) != kind(given)) return path.empty() ? "(the record)" : path;
  if (shape.is_object()) {
    for (const auto& [key, value] : shape.items()) {
      const std::string here = path.empty() ? key : path + "." + key;
      const auto it = given.find(key);
      if (it == given.end()) return here + " (missing)";
      if (!(value.is_null() || it->is_null())) {
        const std::string bad = FirstMismatch(value, *it, here);
        if (!bad.empty()) return bad;
      }
    }
  }
  return "";
}

// A record with every optional part present, as the shape of the schema.
json FullShape();

json RecordJson(const RunRecord& r) {
  json j = {{"schema_version", r.schema_version},
            {"scenario", r.scenario},
            {"scenario_file", r.scenario_file},
            {"seed", r.seed},
            {"model_source", r.model_source},
            {"execution_mode", r.execution_mode},
            {"versions", r.versions},
            {"outcome", r.outcome},
            {"failure_reason", r.failure_reason},
            {"failure", r.failure},
            {"plan", r.plan},
            {"execution", r.execution},
            {"modelling", r.modelling},
            {"stages", StagesJson(r.stages)},
            {"video", r.video},
            {"timings", TimingsJson(r.timings)}};
  if (r.eval) PutEval(j, *r.eval);
  return j;
}

RunRecord RecordFrom(const json& j) {
  RunRecord r;
  j.at("schema_version").get_to(r.schema_version);
  j.at("scenario").get_to(r.scenario);
  j.at("scenario_file").get_to(r.scenario_file);
  j.at("seed").get_to(r.seed);
  j.at("model_source").get_to(r.model_source);
  j.at("execution_mode").get_to(r.execution_mode);
  j.at("versions").get_to(r.versions);
  j.at("outcome").get_to(r.outcome);
  j.at("failure_reason").get_to(r.failure_reason);
  j.at("failure").get_to(r.failure);
  j.at("plan").get_to(r.plan);
  j.at("execution").get_to(r.execution);
  j.at("modelling").get_to(r.modelling);
  r.stages = StagesFrom(j.at("stages"));
  j.at("video").get_to(r.video);
  r.timings = TimingsFrom(j.at("timings"));
  r.eval = EvalFrom(j);
  return r;
}

// Throws RunRecordError unless every empty metric of q (at `path` in the
// record) has a reason and every reason belongs to an empty metric.
void CheckNullReasons(const ModelQuality& q, const std::string& path,
                      const std::string& source) {
  for (const auto& [name, metric] : QualityMetrics()) {
    const bool has_reason = q.null_reasons.count(name) > 0;
    if (!(q.*metric) && !has_reason) {
      throw RunRecordError(fmt::format(
          "{}: {}.{} is null without a reason in {}.null_reasons; a record "
          "says why a metric has no value (re-run it with this climbsim)",
          source, path, name, path));
    }
    if ((q.*metric) && has_reason) {
      throw RunRecordError(fmt::format(
          "{}: {}.null_reasons.{}: {} has a value ({}), so it has no reason "
          "to be null",
          source, path, name, name, *(q.*metric)));
    }
  }
  // (the key as a plain reference: C++17 lambdas cannot capture a structured
  // binding, which clang refuses and GCC allows)
  for (const auto& entry : q.null_reasons) {
    const std::string& name = entry.first;
    const auto& metrics = QualityMetrics();
    if (std::none_of(metrics.begin(), metrics.end(),
                     [&](const auto& m) { return m.first == name; })) {
      throw RunRecordError(
          fmt::format("{}: {}.null_reasons.{}: not a metric that can be null",
                      source, path, name));
    }
  }
}

void CheckNullReasons(const RunRecord& r, const std::string& source) {
  if (r.modelling) CheckNullReasons(r.modelling->quality, "modelling", source);
  if (r.stages.model) {
    CheckNullReasons(r.stages.model->initial, "stages.model.initial", source);
    CheckNullReasons(r.stages.model->tem, "stages.model.tem", source);
  }
}

// what changed since an older schema version, for the refusal message
std::string SinceVersion(const json& version) {
  if (version.is_number_integer() && version.get<long long>() == 1) {
    return " (version 1 wrote a modelling metric with nothing to measure as "
           "1 or 0; version 2 writes null and the reason)";
  }
  return "";
}

json FullShape() {
  RunRecord r;
  r.failure.emplace();
  r.plan.emplace();
  r.execution.emplace();
  r.modelling.emplace();
  return RecordJson(r);
}

// A record with every part there is, the optional ones and one executed
// step included: each number of the schema as the JSON type its C++ type
// is written as (an int a signed integer, a std::uint64_t an unsigned one,
// a double a float).
json EveryPartShape() {
  RunRecord r = {};
  r.failure.emplace().step = 0;
  r.failure->member = "";
  r.plan.emplace();
  ExecutedStepRecord& step = r.execution.emplace().steps.emplace_back();
  step.look.emplace();
  step.rest_plan.emplace().grasps.emplace_back();
  step.held.emplace().offset_before = 0.0;
  step.linkers.emplace();
  step.search.emplace().q.push_back(0.0);
  step.search->added.emplace_back();
  r.modelling.emplace().held.emplace().offset_before = 0.0;
  r.stages.scan.emplace();
  r.stages.map.emplace().ate_rmse = 0.0;
  r.stages.map->ate_max = 0.0;
  r.stages.model.emplace();
  r.video.emplace();
  r.timings = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
  r.eval.emplace().work = "";
  r.eval->exit_code = 0;
  r.eval->signal = 0;
  return RecordJson(r);
}

// What is wrong with the first integer field of `given` that does not hold
// an integer its C++ type can take (`shape` is EveryPartShape()): "path:
// value is not allowed; expected ...", "" when every one does. nlohmann
// converts a float to an int with a cast, undefined beyond the int's range,
// and wraps a negative or too large integer silently. Other types are left
// to the reader's type check.
std::string FirstBadInteger(const json& shape, const json& given,
                            const std::string& path) {
  const std::string where = path.empty() ? "(the record)" : path;
  if (shape.is_number_unsigned()) {
    if (!given.is_number() || given.is_number_unsigned()) return "";
    return fmt::format("{}: {} is not allowed; expected an integer in [0, {}]",
                       where, given.dump(),
                       std::numeric_limits<std::uint64_t>::max());
  }
  if (shape.is_number_integer()) {
    constexpr auto lo = std::numeric_limits<int>::min();
    constexpr auto hi = std::numeric_limits<int>::max();
    if (!given.is_number()) return "";
    if (given.is_number_unsigned() && given.get<std::uint64_t>() <= hi)
      return "";
    if (given.is_number_integer() && !given.is_number_unsigned() &&
        given.get<std::int64_t>() >= lo && given.get<std::int64_t>() <= hi)
      return "";
    return fmt::format("{}: {} is not allowed; expected an integer in [{}, {}]",
                       where, given.dump(), lo, hi);
  }
  if (shape.is_object() && given.is_object()) {
    for (const auto& [key, value] : shape.items()) {
      const auto it = given.find(key);
      if (it == given.end()) continue;
      const std::string bad =
          FirstBadInteger(value, *it, path.empty() ? key : path + "." + key);
      if (!bad.empty()) return bad;
    }
  }
  if (shape.is_array() && !shape.empty() && given.is_array()) {
    for (size_t i = 0; i < given.size(); ++i) {
      const std::string bad =
          FirstBadInteger(shape[0], given[i], fmt::format("{}[{}]", path, i));
      if (!bad.empty()) return bad;
    }
  }
  return "";
}

}  // namespace

std::string RunRecordToJson(const RunRecord& record) {
  return RecordJson(record).dump(2) + "\n";
}

std::string StageRecordsToJson(const StageRecords& stages) {
  return StagesJson(stages).dump(2) + "\n";
}

RunRecord ParseRunRecord(const std::string& text, const std::string& source) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {
    // a syntax error, or a number beyond double's range (out_of_range 406)
    throw RunRecordError(fmt::format(
        "{}: not a run record: it is not JSON ({})", source, e.what()));
  }
  if (!j.is_object()) {
    throw RunRecordError(
        fmt::format("{}: not a run record: expected a JSON object, got {}",
                    source, j.type_name()));
  }
  // the version first: a record of another schema is refused as a whole
  const auto version = j.find("schema_version");
  if (version == j.end() || !version->is_number_integer() ||
      version->get<long long>() != kRunRecordSchemaVersion) {
    throw RunRecordError(fmt::format(
        "{}: run record schema_version {}, this climbsim reads version {}{}; "
        "re-run it with this climbsim (eval --resume reruns it)",
        source, version == j.end() ? "missing" : version->dump(),
        kRunRecordSchemaVersion,
        version == j.end() ? "" : SinceVersion(*version)));
  }
  static const json kEveryPart = EveryPartShape();
  const std::string bad_integer = FirstBadInteger(kEveryPart, j, "");
  if (!bad_integer.empty()) {
    throw RunRecordError(
        fmt::format("{}: not a valid run record: {}", source, bad_integer));
  }
  RunRecord r;
  try {
    r = RecordFrom(j);
  } catch (const json::exception& e) {
    const std::string field = FirstMismatch(FullShape(), j, "");
    throw RunRecordError(fmt::format("{}: not a valid run record: {}{}", source,
                                     field.empty() ? "" : field + ": ",
                                     e.what()));
  }
  CheckNullReasons(r, source);
  if (r.outcome != "success" && r.outcome != "failure" &&
      r.outcome != "crash") {
    throw RunRecordError(fmt::format(
        "{}: outcome \"{}\": expected \"success\", \"failure\" or \"crash\"",
        source, r.outcome));
  }
  return r;
}

RunRecord ReadRunRecord(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw RunRecordError(fmt::format(
        "{}: cannot read the run record (missing or unreadable)", path));
  }
  std::ostringstream text;
  text << in.rdbuf();
  return ParseRunRecord(text.str(), path);
}

}  // namespace climb::scenarios
