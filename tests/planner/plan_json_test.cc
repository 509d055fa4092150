// plan.json: the writer (PlanToJson) and the reader (PlanFromJson) agree,
// and the reader refuses what a plan cannot be, naming the field.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "planner/planner.h"

namespace climb::planner {
namespace {

using nlohmann::json;

Grasp G(int gripper, const std::string& member, double s, double angle) {
  Grasp g;
  g.gripper = gripper;
  g.member = member;
  g.s = s;
  g.angle = angle;
  return g;
}

// two steps: gripper 2 swings to m1, then gripper 1 to m2; numbers that a
// reader rounding through float or a short decimal would change
PlanResult TwoSteps() {
  PlanResult plan;
  plan.found = true;
  plan.statistics.seed = 18446744073709551615ull;
  plan.grasps = {G(1, "m0", 0.1 + 0.2, -3.141592653589793),
                 G(2, "m1", 1e-300, 2.0 / 3.0), G(1, "m2", 2.5, 0.0)};
  for (int k = 0; k < 2; ++k) {
    PlanStep step;
    step.swing = k == 0 ? 2 : 1;
    step.base = plan.grasps[k];
    step.target = plan.grasps[k + 1];
    step.t = {0.0, 0.7, 1.0 / 3.0 + 1.0};
    step.q = {models::JointVector::Zero(),
              models::JointVector::Constant(0.1 * (k + 1)),
              models::JointVector::LinSpaced(5, -1.5, 1.5 + 1e-12)};
    // the first step knows where its approach starts, the second does not
    step.approach_start = k == 0 ? 1 : -1;
    plan.steps.push_back(step);
  }
  return plan;
}

TEST(PlanJson, ReadsBackWhatItWritesBitForBit) {
  const PlanResult plan = TwoSteps();
  const PlanResult back = PlanFromJson(PlanToJson(plan), "plan.json");
  EXPECT_TRUE(back.found);
  EXPECT_EQ(back.statistics.seed, plan.statistics.seed);
  ASSERT_EQ(back.grasps.size(), 3u);
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(back.grasps[i].gripper, plan.grasps[i].gripper);
    EXPECT_EQ(back.grasps[i].member, plan.grasps[i].member);
    EXPECT_EQ(back.grasps[i].s, plan.grasps[i].s);
    EXPECT_EQ(back.grasps[i].angle, plan.grasps[i].angle);
  }
  ASSERT_EQ(back.steps.size(), 2u);
  for (size_t k = 0; k < 2; ++k) {
    EXPECT_EQ(back.steps[k].swing, plan.steps[k].swing);
    EXPECT_EQ(back.steps[k].approach_start, plan.steps[k].approach_start);
    EXPECT_EQ(back.steps[k].t, plan.steps[k].t);
    ASSERT_EQ(back.steps[k].q.size(), 3u);
    for (size_t i = 0; i < 3; ++i) {
      EXPECT_EQ(back.steps[k].q[i], plan.steps[k].q[i]);
    }
  }
  // the keys the CLI adds, and a plan that was not found, are read too
  json j = json::parse(PlanToJson(plan));
  j["goal"] = {{"point", {0, 0, 1}}, {"tolerance", 0.15}};
  j["versions"] = {{"mujoco", "2.2.2"}};
  EXPECT_EQ(PlanFromJson(j.dump(), "cli.json").steps.size(), 2u);
  PlanResult none;
  none.reason = "no plan: goal unreachable";
  none.grasps = {plan.grasps[0]};
  const PlanResult read = PlanFromJson(PlanToJson(none), "none.json");
  EXPECT_FALSE(read.found);
  EXPECT_EQ(read.reason, none.reason);
}

// plan.json files as `climbsim run` wrote them (with the keys
// scenarios::PlanFileJson adds), kept as the plan fuzzer's seeds
TEST(PlanJson, ReadsThePlansRunWrote) {
  const std::filesystem::path dir =
      std::filesystem::path(CLIMB_SOURCE_DIR) / "tests/fuzz/corpus/plan_fuzz";
  const auto read = [&](const char* name) {
    std::ifstream in(dir / name);
    std::stringstream text;
    text << in.rdbuf();
    return PlanFromJson(text.str(), name);
  };
  const PlanResult two = read("exp1_first_2_steps.json");
  EXPECT_TRUE(two.found);
  EXPECT_EQ(two.grasps.size(), 3u);
  ASSERT_EQ(two.steps.size(), 2u);
  EXPECT_EQ(two.steps[0].t.front(), 0.0);
  EXPECT_EQ(two.grasps[0].member, "m1");  // exp1's start
  const PlanResult none = read("no_plan.json");
  EXPECT_FALSE(none.found);
  EXPECT_TRUE(none.steps.empty());
  EXPECT_FALSE(none.reason.empty());
}

// the message of the PlanFormatError that `j` gives
std::string ErrorOf(const json& j) {
  try {
    PlanFromJson(j.dump(), "p.json");
  } catch (const PlanFormatError& e) {
    return e.what();
  }
  return "";
}

TEST(PlanJson, RefusesWhatAPlanCannotBeNamingTheField) {
  const json good = json::parse(PlanToJson(TwoSteps()));
  json j = good;
  j["grasps"][1]["gripper"] = 3;
  EXPECT_EQ(ErrorOf(j),
            "p.json: grasps[1].gripper: 3 is not allowed; "
            "expected 1 or 2");
  j = good;
  j["steps"][1]["waypoints"][2]["t"] = 0.5;  // before 0.7
  EXPECT_EQ(ErrorOf(j),
            "p.json: steps[1].waypoints[2].t: 0.5 is not "
            "allowed; expected a time after 0.7 (s)");
  j = good;
  j["steps"][0]["waypoints"][1]["q"].erase(4);
  EXPECT_EQ(ErrorOf(j),
            "p.json: steps[0].waypoints[1].q: "
            "[0.1,0.1,0.1,0.1] is not allowed; expected 5 joint "
            "angles (rad)");
  j = good;
  j["steps"][1]["base"]["s"] = 0.5;  // not where gripper 2 closed
  EXPECT_EQ(ErrorOf(j).rfind("p.json: steps[1].base: ", 0), 0u) << ErrorOf(j);
  EXPECT_NE(ErrorOf(j).find("expected the grasp before it in grasps"),
            std::string::npos);
  j = good;
  j["steps"][0]["swing_gripper"] = 1;
  EXPECT_EQ(ErrorOf(j),
            "p.json: steps[0].swing_gripper: 1 is not allowed; "
            "expected the gripper of the target, not of the base");
  j = good;
  j["steps"].erase(1);
  EXPECT_EQ(ErrorOf(j).rfind("p.json: steps: ", 0), 0u);
  EXPECT_NE(ErrorOf(j).find("one step between each two of the 3 grasps"),
            std::string::npos);
  j = good;
  j["steps"][0]["approach_start"] = 3;  // of waypoints 0..2
  EXPECT_EQ(ErrorOf(j),
            "p.json: steps[0].approach_start: 3 is not allowed; expected a "
            "waypoint index 0..2");
  j = good;
  j["found"] = false;
  EXPECT_NE(ErrorOf(j).find("expected no steps (found is false)"),
            std::string::npos);
  j = good;
  j["speed"] = 2;
  EXPECT_EQ(ErrorOf(j).rfind("p.json: speed: 2 is not allowed; expected no "
                             "such key (keys: found, reason, seed",
                             0),
            0u)
      << ErrorOf(j);
  j = good;
  j.erase("reason");
  EXPECT_EQ(ErrorOf(j), "p.json: reason: missing");
  // a number beyond double's range is no JSON number of a plan
  std::string text = good.dump();
  text.replace(text.find("\"angle\":0.0"), 11, "\"angle\":1e400");
  EXPECT_EQ(ErrorOf(json::parse(good.dump())), "");
  try {
    PlanFromJson(text, "big.json");
    ADD_FAILURE() << "1e400 was read";
  } catch (const PlanFormatError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("big.json: not JSON: ", 0), 0u);
  }
}

}  // namespace
}  // namespace climb::planner
