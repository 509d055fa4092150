#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "planner/planner.h"

namespace climb::planner {
namespace {

using nlohmann::json;

json GraspJson(const Grasp& g) {
  return {{"gripper", g.gripper},
          {"member", g.member},
          {"s", g.s},
          {"angle", g.angle}};
}

}  // namespace

std::string PlanToJson(const PlanResult& r) {
  json j;
  j["found"] = r.found;
  j["reason"] = r.reason;
  j["seed"] = r.statistics.seed;
  j["grasps"] = json::array();
  for (const Grasp& g : r.grasps) j["grasps"].push_back(GraspJson(g));
  j["steps"] = json::array();
  for (const PlanStep& s : r.steps) {
    json step = {{"swing_gripper", s.swing},
                 {"base", GraspJson(s.base)},
                 {"target", GraspJson(s.target)},
                 {"waypoints", json::array()}};
    if (s.approach_start >= 0) step["approach_start"] = s.approach_start;
    for (size_t i = 0; i < s.q.size(); ++i) {
      step["waypoints"].push_back(
          {{"t", s.t[i]},
           {"q", {s.q[i][0], s.q[i][1], s.q[i][2], s.q[i][3], s.q[i][4]}}});
    }
    j["steps"].push_back(step);
  }
  const PlanStatistics& st = r.statistics;
  double ompl_total = 0;
  for (double t : st.ompl_seconds) ompl_total += t;
  json steps_time = json::array();
  for (const PlanStep& s : r.steps)
    steps_time.push_back({{"seconds", s.seconds},
                          {"ompl_seconds", s.ompl_seconds},
                          {"validity_checks", s.validity_checks}});
  j["statistics"] = {{"grasp_candidates", st.grasp_candidates},
                     {"graph_nodes", st.graph_nodes},
                     {"graph_edges", st.graph_edges},
                     {"expansions", st.expansions},
                     {"edges_validated", st.edges_validated},
                     {"edges_failed", st.edges_failed},
                     {"edges_deferred", st.edges_deferred},
                     {"ompl_calls", st.ompl_calls},
                     {"ompl_seconds", st.ompl_seconds},
                     {"ompl_seconds_total", ompl_total},
                     {"validity_checks", st.validity_checks},
                     {"mujoco_checks", st.mujoco_checks},
                     {"candidates_seconds", st.candidates_seconds},
                     {"search_seconds", st.search_seconds},
                     {"total_seconds", st.total_seconds},
                     {"wall_clock_stops", st.wall_clock_stops},
                     {"time_limit_reached", st.time_limit_reached},
                     {"plan_steps", steps_time},
                     {"seed", st.seed}};
  j["failed_steps"] = r.failed_steps;
  j["members"] = json::array();
  for (const MemberGraspInfo& m : r.members) {
    j["members"].push_back({{"id", m.member_id},
                            {"diameter", m.diameter},
                            {"candidates", m.candidates},
                            {"excluded_because", m.excluded_because}});
  }
  return j.dump(2) + "\n";
}

namespace {

// reads the fields of one JSON value, each error naming the file and the
// field's path (steps[2].waypoints[0].q[4])
class Reader {
 public:
  explicit Reader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void Fail(const std::string& path, const json& value,
                         const std::string& rule) const {
    std::string shown = value.dump();
    if (shown.size() > 60) shown = shown.substr(0, 57) + "...";
    throw PlanFormatError(fmt::format("{}: {}: {} is not allowed; expected {}",
                                      source_, path, shown, rule));
  }
  const json& Key(const json& object, const std::string& path,
                  const std::string& key) const {
    const auto it = object.find(key);
    if (it == object.end()) {
      throw PlanFormatError(fmt::format("{}: {}{}{}: missing", source_, path,
                                        path.empty() ? "" : ".", key));
    }
    return *it;
  }
  void Keys(const json& object, const std::string& path,
            const std::vector<std::string>& allowed) const {
    if (!object.is_object()) Fail(path, object, "an object");
    for (const auto& [key, value] : object.items()) {
      if (std::find(allowed.begin(), allowed.end(), key) == allowed.end()) {
        Fail(path.empty() ? key : path + "." + key, value,
             fmt::format("no such key (keys: {})", Join(allowed)));
      }
    }
  }
  double Number(const json& j, const std::string& path) const {
    if (!j.is_number()) Fail(path, j, "a number");
    const double v = j.get<double>();
    if (!std::isfinite(v)) Fail(path, j, "a finite number");
    return v;
  }
  int Gripper(const json& j, const std::string& path) const {
    if (!j.is_number_integer() ||
        (j.get<long long>() != 1 && j.get<long long>() != 2)) {
      Fail(path, j, "1 or 2");
    }
    return static_cast<int>(j.get<long long>());
  }
  std::string String(const json& j, const std::string& path) const {
    if (!j.is_string()) Fail(path, j, "a string");
    return j.get<std::string>();
  }
  const json& Array(const json& j, const std::string& path) const {
    if (!j.is_array()) Fail(path, j, "an array");
    return j;
  }

 private:
  static std::string Join(const std::vector<std::string>& v) {
    std::string out;
    for (const std::string& s : v) out += (out.empty() ? "" : ", ") + s;
    return out;
  }
  std::string source_;
};

Grasp ReadGrasp(const Reader& r, const json& j, const std::string& path) {
  r.Keys(j, path, {"gripper", "member", "s", "angle"});
  Grasp g;
  g.gripper = r.Gripper(r.Key(j, path, "gripper"), path + ".gripper");
  g.member = r.String(r.Key(j, path, "member"), path + ".member");
  if (g.member.empty()) r.Fail(path + ".member", j["member"], "a member id");
  g.s = r.Number(r.Key(j, path, "s"), path + ".s");
  if (g.s < 0)
    r.Fail(path + ".s", j["s"], "a number >= 0 (m along the member)");
  g.angle = r.Number(r.Key(j, path, "angle"), path + ".angle");
  return g;
}

bool SameGrasp(const Grasp& a, const Grasp& b) {
  return a.gripper == b.gripper && a.member == b.member && a.s == b.s &&
         a.angle == b.angle;
}

void ReadWaypoints(const Reader& r, const json& j, const std::string& path,
                   PlanStep* step) {
  const json& list = r.Array(j, path);
  if (list.empty()) r.Fail(path, list, "at least one waypoint");
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string at = fmt::format("{}[{}]", path, i);
    r.Keys(list[i], at, {"t", "q"});
    const double t = r.Number(r.Key(list[i], at, "t"), at + ".t");
    const double before = step->t.empty() ? -1.0 : step->t.back();
    if (step->t.empty() ? t != 0 : !(t > before)) {
      r.Fail(at + ".t", list[i]["t"],
             step->t.empty() ? "0 (a step starts at t = 0)"
                             : fmt::format("a time after {} (s)", before));
    }
    const json& q = r.Array(r.Key(list[i], at, "q"), at + ".q");
    if (q.size() != 5) r.Fail(at + ".q", q, "5 joint angles (rad)");
    models::JointVector joints;
    for (int k = 0; k < 5; ++k) {
      joints[k] = r.Number(q[k], fmt::format("{}.q[{}]", at, k));
    }
    step->t.push_back(t);
    step->q.push_back(joints);
  }
}

PlanStep ReadStep(const Reader& r, const json& j, const std::string& path,
                  const Grasp& before, const Grasp& after) {
  r.Keys(j, path,
         {"swing_gripper", "base", "target", "waypoints", "approach_start"});
  PlanStep step;
  step.swing =
      r.Gripper(r.Key(j, path, "swing_gripper"), path + ".swing_gripper");
  step.base = ReadGrasp(r, r.Key(j, path, "base"), path + ".base");
  step.target = ReadGrasp(r, r.Key(j, path, "target"), path + ".target");
  if (step.target.gripper != step.swing || step.base.gripper == step.swing) {
    r.Fail(path + ".swing_gripper", j["swing_gripper"],
           "the gripper of the target, not of the base");
  }
  if (!SameGrasp(step.base, before)) {
    r.Fail(path + ".base", j["base"], "the grasp before it in grasps");
  }
  if (!SameGrasp(step.target, after)) {
    r.Fail(path + ".target", j["target"], "the grasp after it in grasps");
  }
  ReadWaypoints(r, r.Key(j, path, "waypoints"), path + ".waypoints", &step);
  // optional: the waypoint where the final approach starts
  if (j.contains("approach_start")) {
    const json& a = j["approach_start"];
    const std::string at = path + ".approach_start";
    if (!a.is_number_integer() || a.get<long long>() < 0 ||
        a.get<long long>() >= static_cast<long long>(step.q.size())) {
      r.Fail(at, a, fmt::format("a waypoint index 0..{}", step.q.size() - 1));
    }
    step.approach_start = a.get<int>();
  }
  return step;
}

}  // namespace

PlanResult PlanFromJson(const std::string& text, const std::string& source) {
  const Reader r(source);
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {
    // a syntax error, or a number beyond double's range (out_of_range)
    throw PlanFormatError(fmt::format("{}: not JSON: {}", source, e.what()));
  }
  r.Keys(j, "",
         {"found", "reason", "seed", "grasps", "steps", "statistics",
          "failed_steps", "members", "goal", "model_source", "scenario",
          "scenario_file", "start_match", "versions"});
  PlanResult plan;
  const json& found = r.Key(j, "", "found");
  if (!found.is_boolean()) r.Fail("found", found, "true or false");
  plan.found = found.get<bool>();
  plan.reason = r.String(r.Key(j, "", "reason"), "reason");
  if (j.contains("seed")) {
    if (!j["seed"].is_number_unsigned()) {
      r.Fail("seed", j["seed"], "an integer >= 0");
    }
    plan.statistics.seed = j["seed"].get<std::uint64_t>();
  }
  const json& grasps = r.Array(r.Key(j, "", "grasps"), "grasps");
  for (size_t i = 0; i < grasps.size(); ++i) {
    plan.grasps.push_back(
        ReadGrasp(r, grasps[i], fmt::format("grasps[{}]", i)));
  }
  const json& steps = r.Array(r.Key(j, "", "steps"), "steps");
  const size_t expected = plan.found ? plan.grasps.size() - 1 : 0;
  if (plan.found ? plan.grasps.empty() || steps.size() != expected
                 : !steps.empty()) {
    r.Fail("steps", steps,
           plan.found ? fmt::format("one step between each two of the {} "
                                    "grasps",
                                    plan.grasps.size())
                      : "no steps (found is false)");
  }
  for (size_t k = 0; k < steps.size(); ++k) {
    plan.steps.push_back(ReadStep(r, steps[k], fmt::format("steps[{}]", k),
                                  plan.grasps[k], plan.grasps[k + 1]));
  }
  return plan;
}

}  // namespace climb::planner
