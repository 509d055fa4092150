#include <nlohmann/json.hpp>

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
                     {"candidates_seconds", st.candidates_seconds},
                     {"search_seconds", st.search_seconds},
                     {"total_seconds", st.total_seconds},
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

}  // namespace climb::planner
