// tem::AddHeldMember: the member a gripper holds, put into a model from the
// grasp and the cloud.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "line_truss.h"
#include "tem/modelling.h"
#include "tem/synthetic.h"

namespace climb::tem {
namespace {

using testing::LineTruss;

// The grasp of member m at s from a, as the gripper measures it.
HeldGrasp GraspOn(const models::Member& m, double s) {
  HeldGrasp g;
  g.centre = m.PointAt(s);
  g.direction = m.Direction();
  g.radius = m.radius;
  return g;
}

// A one-sided scan (from −y, 2 mm noise) without the stretch of member 0
// that the robot's gripper and wrist hide: `shadow` each side of s_grasp.
PointCloud ScanWithShadow(const models::Truss& t, double s_grasp,
                          double shadow) {
  SyntheticOptions o;
  o.ground = false;
  o.gaps = {{0, s_grasp - shadow, s_grasp + shadow}};
  return SampleTrussCloud(t, o);
}

// how far along and across the held member's line the true member's ends lie
void ExpectOnTrueMember(const models::Member& held, const models::Member& truth,
                        double end_tolerance) {
  for (const Eigen::Vector3d& e : {truth.a, truth.b}) {
    // the held axis is the grasp's own: exact
    EXPECT_LT(models::DistanceToAxis(e, held), 1e-9 + end_tolerance);
  }
  EXPECT_NEAR(held.Length(), truth.Length(), 2 * end_tolerance);
  const Eigen::Vector3d u = truth.Direction();
  const Eigen::Vector3d d = held.Direction();
  EXPECT_NEAR(std::abs(u.dot(d)), 1.0, 1e-12);
}

// The end tolerance of a slid member: the gap rule ends it at the last
// surface point, which lies within a density bin (20 mm) of the true end.
constexpr double kEndTolerance = 0.02;

TEST(HeldMember, AMissingMemberIsAddedWithTheExtentOfItsSurface) {
  const models::Truss t = LineTruss({-0.8, 0.8});
  const models::Member& truth = t.members[0];  // 1.5 m
  // the robot hides 0.15 m each side of its grasp: the jaws (0.05 m) and
  // 0.1 m more, within HeldGrasp::hidden
  const PointCloud cloud = ScanWithShadow(t, 0.75, 0.15);
  const HeldMemberResult r =
      AddHeldMember(cloud, {}, GraspOn(truth, 0.75), TemOptions{});
  ASSERT_EQ(r.members.size(), 1u);
  EXPECT_TRUE(r.added);
  EXPECT_TRUE(r.replaced.empty());
  EXPECT_EQ(r.members[r.held].id, "m0");
  EXPECT_TRUE(std::isinf(r.offset_before));
  ExpectOnTrueMember(r.members[r.held], truth, kEndTolerance);
  EXPECT_DOUBLE_EQ(r.members[r.held].radius, truth.radius);
}

TEST(HeldMember, AModelledMemberOffTheGraspIsReplacedOnTheHeldAxis) {
  const models::Truss t = LineTruss({-0.8, 0.8});
  const PointCloud cloud = ScanWithShadow(t, 0.5, 0.12);
  // the model's piece of the member: 30 mm off, a little tilted, short
  models::Member piece = t.members[0];
  piece.id = "m7";
  piece.a = t.members[0].PointAt(0.9) + Eigen::Vector3d(0, 0, 0.03);
  piece.b = t.members[0].PointAt(1.4) + Eigen::Vector3d(0, 0.01, 0.035);
  piece.radius = 0.03;
  models::Member other;  // a parallel member 0.3 m away stays
  other.id = "m2";
  other.a = {-0.75, 0, 1.3};
  other.b = {0.75, 0, 1.3};
  other.radius = 0.025;
  const HeldMemberResult r = AddHeldMember(
      cloud, {other, piece}, GraspOn(t.members[0], 0.5), TemOptions{});
  ASSERT_EQ(r.members.size(), 2u);
  EXPECT_FALSE(r.added);
  ASSERT_EQ(r.replaced.size(), 1u);
  EXPECT_EQ(r.replaced[0], "m7");
  EXPECT_EQ(r.members[r.held].id, "m7");
  EXPECT_EQ(r.members[0].id, "m2");
  // the nearest modelled axis was the parallel member's, 0.3 m away
  EXPECT_NEAR(r.offset_before, 0.3, 1e-9);
  ExpectOnTrueMember(r.members[r.held], t.members[0], kEndTolerance);
}

TEST(HeldMember, ACollinearMemberBeyondALinkerIsKept) {
  // two members on one line, 0.1 m of linker between them
  const models::Truss t = LineTruss({-1.0, 0.0, 1.0});
  const PointCloud cloud = ScanWithShadow(t, 0.45, 0.12);
  const HeldMemberResult r = AddHeldMember(
      cloud, {t.members[1]}, GraspOn(t.members[0], 0.45), TemOptions{});
  ASSERT_EQ(r.members.size(), 2u);
  EXPECT_TRUE(r.added);
  EXPECT_EQ(r.members[0].id, "m1");
  EXPECT_EQ(r.members[r.held].id, "m0");  // the first free id
  ExpectOnTrueMember(r.members[r.held], t.members[0], kEndTolerance);
}

TEST(HeldMember, WithoutPointsTheJawsAreTheMember) {
  const models::Truss t = LineTruss({-0.8, 0.8});
  HeldGrasp g = GraspOn(t.members[0], 0.6);
  g.half_width = 0.04;
  const HeldMemberResult r = AddHeldMember(PointCloud{}, {}, g, TemOptions{});
  ASSERT_EQ(r.members.size(), 1u);
  EXPECT_NEAR(r.members[0].Length(), 0.08, 1e-12);
  EXPECT_LT((0.5 * (r.members[0].a + r.members[0].b) - g.centre).norm(), 1e-12);
}

TEST(HeldMember, BadGraspsAreRefused) {
  const models::Truss t = LineTruss({-0.8, 0.8});
  HeldGrasp g = GraspOn(t.members[0], 0.6);
  g.radius = 0;
  EXPECT_THROW(AddHeldMember(PointCloud{}, {}, g, TemOptions{}),
               std::invalid_argument);
  g = GraspOn(t.members[0], 0.6);
  g.centre.x() = std::nan("");
  EXPECT_THROW(AddHeldMember(PointCloud{}, {}, g, TemOptions{}),
               std::invalid_argument);
  g = GraspOn(t.members[0], 0.6);
  g.direction.setZero();
  EXPECT_THROW(AddHeldMember(PointCloud{}, {}, g, TemOptions{}),
               std::invalid_argument);
}

}  // namespace
}  // namespace climb::tem
