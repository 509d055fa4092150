#include "planner/planner.h"

#include <gtest/gtest.h>

#include <chrono>

#include "planner/kinematics.h"
#include "scenarios/scenario.h"

namespace climb::planner {
namespace {

scenarios::Scenario Shipped(const std::string& name) {
  return scenarios::LoadScenario(std::string(CLIMB_SOURCE_DIR) +
                                 "/scenarios/" + name + ".yaml");
}

PlanResult Plan(const scenarios::Scenario& sc, const PlannerOptions& o = {}) {
  return PlanClimb(sc.truss, sc.start, sc.goal.point, sc.goal.tolerance, {},
                   o);
}

TEST(PlanClimb, Exp1) {
  const auto sc = Shipped("exp1");
  const PlanResult r = Plan(sc);
  ASSERT_TRUE(r.found) << r.reason;
  std::cerr << PlanToJson(r).substr(0, 3000) << "\n";
}

}  // namespace
}  // namespace climb::planner
