// libFuzzer target: plan.json's reader, planner::PlanFromJson. A
// PlanFormatError is a correct rejection. A plan that is read must survive
// the round trip: written again by PlanToJson, it reads back to the same
// grasps, steps, times and joint angles, bit for bit. Any other exception,
// a difference, a crash, a hang or a sanitizer report is a finding.

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "fuzz_files.h"
#include "planner/planner.h"

namespace {

using climb::planner::Grasp;
using climb::planner::PlanResult;

bool Same(const Grasp& a, const Grasp& b) {
  return a.gripper == b.gripper && a.member == b.member && a.s == b.s &&
         a.angle == b.angle;
}

bool Same(const PlanResult& a, const PlanResult& b) {
  if (a.found != b.found || a.reason != b.reason ||
      a.statistics.seed != b.statistics.seed ||
      a.grasps.size() != b.grasps.size() || a.steps.size() != b.steps.size())
    return false;
  for (size_t i = 0; i < a.grasps.size(); ++i) {
    if (!Same(a.grasps[i], b.grasps[i])) return false;
  }
  for (size_t k = 0; k < a.steps.size(); ++k) {
    const auto& s = a.steps[k];
    const auto& t = b.steps[k];
    if (s.swing != t.swing || !Same(s.base, t.base) ||
        !Same(s.target, t.target) || s.t != t.t || s.q.size() != t.q.size())
      return false;
    for (size_t i = 0; i < s.q.size(); ++i) {
      if (s.q[i] != t.q[i]) return false;
    }
  }
  return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data,
                                      std::size_t size) {
  const std::string text(climb::fuzz::AsText(data, size));
  PlanResult plan;
  try {
    plan = climb::planner::PlanFromJson(text, "fuzz.json");
  } catch (const climb::planner::PlanFormatError&) {
    return 0;
  }
  const PlanResult again = climb::planner::PlanFromJson(
      climb::planner::PlanToJson(plan), "written.json");
  if (!Same(plan, again)) std::abort();
  return 0;
}
