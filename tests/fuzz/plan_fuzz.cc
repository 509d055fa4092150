// libFuzzer target: plan.json. climbsim has no reader of plan.json (run and
// plan only write it; the tests read it with Python), so this target fuzzes
// what consumes a plan's content: a plan in plan.json's schema becomes the
// joint trajectories of scenarios::ExecutionSteps, which sim::ExecuteClimb
// runs open loop in MuJoCo against exp1's true scene, as `run` executes a
// plan. The harness's own decoding of the JSON (steps: swing_gripper,
// target, waypoints {t, q}) skips input that does not fit the schema's
// types; what it passes on is up to the execution path, whose documented
// rejection is std::invalid_argument (a bad trajectory or gripper). Anything
// else, a crash, a hang or a sanitizer report is a finding. Each input
// simulates seconds of a climb, so this target runs at a few inputs a
// second, not thousands.

#include <cstddef>
#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>

#include "fuzz_files.h"
#include "planner/planner.h"
#include "scenarios/climb.h"
#include "scenarios/scenario.h"
#include "sim/execution.h"
#include "sim/scene.h"
#include "sim/world.h"

namespace {

using nlohmann::json;

// exp1 and the MJCF of its true scene, the robot at its start grasp
struct Exp1 {
  climb::scenarios::Scenario scenario;
  std::string mjcf;
};

const Exp1& TheScenario() {
  static const Exp1 exp1 = [] {
    Exp1 e{
        climb::scenarios::LoadScenario(CLIMB_SOURCE_DIR "/scenarios/exp1.yaml"),
        ""};
    e.mjcf = climb::sim::BuildScene(e.scenario.truss, e.scenario.start);
    return e;
  }();
  return exp1;
}

// an int of the JSON, when it is one (nlohmann's own conversion of a float
// beyond int's range would be undefined behaviour in the harness)
std::optional<int> IntOf(const json& j) {
  if (!j.is_number_integer()) return std::nullopt;
  const auto v = j.get<long long>();
  if (v < std::numeric_limits<int>::min() ||
      v > std::numeric_limits<int>::max())
    return std::nullopt;
  return static_cast<int>(v);
}

// one step of plan.json as PlanStep; nullopt when a field has another type
std::optional<climb::planner::PlanStep> StepOf(const json& j) {
  climb::planner::PlanStep step;
  if (!j.is_object() || !j.contains("swing_gripper") ||
      !j.contains("waypoints") || !j["waypoints"].is_array())
    return std::nullopt;
  const auto swing = IntOf(j["swing_gripper"]);
  if (!swing) return std::nullopt;
  step.swing = *swing;
  if (j.contains("target") && j["target"].is_object()) {
    const json& target = j["target"];
    if (target.contains("member") && target["member"].is_string())
      step.target.member = target["member"].get<std::string>();
    if (target.contains("s") && target["s"].is_number())
      step.target.s = target["s"].get<double>();
  }
  for (const json& w : j["waypoints"]) {
    if (!w.is_object() || !w.contains("t") || !w["t"].is_number() ||
        !w.contains("q") || !w["q"].is_array() || w["q"].size() != 5)
      return std::nullopt;
    climb::models::JointVector q;
    for (int k = 0; k < 5; ++k) {
      if (!w["q"][k].is_number()) return std::nullopt;
      q[k] = w["q"][k].get<double>();
    }
    step.t.push_back(w["t"].get<double>());
    step.q.push_back(q);
  }
  return step;
}

// the steps of a plan.json text; nullopt when it does not fit the schema
std::optional<climb::planner::PlanResult> PlanOf(const std::string& text) {
  const json j = json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (!j.is_object() || !j.contains("steps") || !j["steps"].is_array())
    return std::nullopt;
  climb::planner::PlanResult plan;
  plan.found = true;
  for (const json& s : j["steps"]) {
    auto step = StepOf(s);
    if (!step) return std::nullopt;
    plan.steps.push_back(std::move(*step));
  }
  return plan;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data,
                                      std::size_t size) {
  const Exp1& exp1 = TheScenario();
  const auto plan = PlanOf(std::string(climb::fuzz::AsText(data, size)));
  if (!plan) return 0;
  climb::sim::World world(exp1.mjcf, "exp1 true scene");
  try {
    climb::sim::ExecuteClimb(
        world, exp1.scenario.truss, climb::scenarios::ExecutionSteps(*plan),
        exp1.scenario.goal.point, exp1.scenario.goal.tolerance);
  } catch (const std::invalid_argument&) {
  }
  return 0;
}
