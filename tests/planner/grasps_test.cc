#include "planner/grasps.h"

#include <gtest/gtest.h>

#include "scenarios/scenario.h"

namespace climb::planner {
namespace {

models::Truss Exp1() {
  return scenarios::LoadScenario(CLIMB_SOURCE_DIR "/scenarios/exp1.yaml").truss;
}

TEST(GraspCandidates, LieOnMemberAxesClearOfLinkersAndEnds) {
  const models::Truss truss = Exp1();
  const models::ClimbotParams params;
  GraspOptions options;
  const GraspCandidates found = FindGraspCandidates(truss, params, options);
  ASSERT_FALSE(found.candidates.empty());
  ASSERT_EQ(found.members.size(), truss.members.size());
  for (const GraspCandidate& c : found.candidates) {
    const models::Member& m = truss.members[c.member];
    EXPECT_EQ(c.member_id, m.id);
    EXPECT_GE(c.s, options.end_clearance - 1e-12);
    EXPECT_LE(c.s, m.Length() - options.end_clearance + 1e-12);
    // on the axis: p = a + s·(b − a)/|b − a| to rounding
    EXPECT_LT(models::DistanceToAxis(c.p_W, m), 1e-12);
    for (const models::Linker& l : truss.linkers) {
      EXPECT_GE((c.p_W - l.position).norm() - l.BoundingRadius(),
                options.linker_clearance - 1e-12);
    }
    EXPECT_GE(2 * m.radius, params.min_pole_diameter - 1e-12);
    EXPECT_LE(2 * m.radius, params.max_pole_diameter + 1e-12);
    EXPECT_TRUE(std::find(c.open.begin(), c.open.end(), true) != c.open.end());
  }
  // every exp1 member is 40-70 mm thick and long enough to hold
  for (const MemberGraspInfo& info : found.members)
    EXPECT_GT(info.candidates, 0) << info.member_id << info.excluded_because;
}

TEST(GraspCandidates, MembersOutsideTheGripperRangeAreExcluded) {
  models::Truss truss;
  truss.members.push_back({"thin", {0, 0, 0.5}, {1, 0, 0.5}, 0.015});
  truss.members.push_back({"thick", {0, 1, 0.5}, {1, 1, 0.5}, 0.045});
  truss.members.push_back({"ok", {0, 2, 0.5}, {1, 2, 0.5}, 0.03});
  const GraspCandidates found = FindGraspCandidates(truss, {}, {});
  for (const GraspCandidate& c : found.candidates) EXPECT_EQ(c.member_id, "ok");
  EXPECT_NE(found.members[0].excluded_because.find("diameter 30.0 mm"),
            std::string::npos)
      << found.members[0].excluded_because;
  EXPECT_NE(found.members[1].excluded_because.find("diameter 90.0 mm"),
            std::string::npos);
  EXPECT_EQ(found.members[2].candidates, 9);  // 0.08 .. 0.92 every 0.1 m
}

TEST(GraspCandidates, ADiameterMarginAdmitsModelledPolesNearTheRange) {
  models::Truss truss;  // 38 and 84 mm: 2 and 4 mm outside 40-80 mm
  truss.members.push_back({"thin", {0, 0, 0.5}, {1, 0, 0.5}, 0.019});
  truss.members.push_back({"thick", {0, 1, 0.5}, {1, 1, 0.5}, 0.042});
  truss.members.push_back({"thinner", {0, 2, 0.5}, {1, 2, 0.5}, 0.016});
  GraspOptions options;
  EXPECT_FALSE(GraspPositionAllowed(truss, 0, 0.5, {}, options, nullptr));
  EXPECT_FALSE(GraspPositionAllowed(truss, 1, 0.5, {}, options, nullptr));
  options.diameter_margin = 0.005;
  EXPECT_TRUE(GraspPositionAllowed(truss, 0, 0.5, {}, options, nullptr));
  EXPECT_TRUE(GraspPositionAllowed(truss, 1, 0.5, {}, options, nullptr));
  std::string why;
  // 32 mm is 8 mm short: beyond the margin
  EXPECT_FALSE(GraspPositionAllowed(truss, 2, 0.5, {}, options, &why));
  EXPECT_NE(why.find("margin of 5 mm"), std::string::npos) << why;
  options.diameter_margin = -0.001;
  EXPECT_THROW(options.Validate(), std::invalid_argument);
}

TEST(GraspCandidates, OrientationsIntoANeighbourAreClosed) {
  // two parallel horizontal members 0.2 m apart: from the lower one, angle 0
  // (world +z, up) points the gripper into the upper one
  models::Truss truss;
  truss.members.push_back({"low", {0, 0, 0.5}, {1, 0, 0.5}, 0.025});
  truss.members.push_back({"high", {0, 0, 0.7}, {1, 0, 0.7}, 0.025});
  const GraspCandidates found = FindGraspCandidates(truss, {}, {});
  bool checked = false;
  for (const GraspCandidate& c : found.candidates) {
    if (c.member_id != "low") continue;
    EXPECT_FALSE(c.AngleOpen(0.0));
    EXPECT_TRUE(c.AngleOpen(M_PI / 2));  // sideways
    checked = true;
  }
  EXPECT_TRUE(checked);
}

TEST(GraspOptions, ValidateNamesTheField) {
  GraspOptions o;
  o.spacing = 0;
  try {
    o.Validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("planner.grasps.spacing = 0"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace climb::planner
