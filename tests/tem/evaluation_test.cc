#include "tem/evaluation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

namespace climb::tem {
namespace {

models::Member M(const std::string& id, Eigen::Vector3d a, Eigen::Vector3d b,
                 double r = 0.03) {
  return models::Member{id, a, b, r};
}

models::Truss Truth() {
  models::Truss t;
  t.members = {M("x", {0, 0, 1}, {2, 0, 1}), M("z", {3, 0, 0}, {3, 0, 2}),
               M("x2", {2.1, 0, 1}, {3, 0, 1})};
  return t;
}

// tolerances: every expected value below is a short computation in doubles
// on coordinates of order 1 m; 1e-12 leaves a thousand ulps for the
// differences of lengths and the acos/atan of the angles
constexpr double kTol = 1e-12;

TEST(Evaluate, KnownErrors) {
  // x: 0.1 m short and tilted by atan(0.02/1.9); z: exact, radius 5 mm off;
  // x2: exact length, 20 mm beside its axis
  const std::vector<models::Member> model = {
      M("a", {0.1, 0, 1}, {2, 0, 1.02}), M("b", {3, 0, 0}, {3, 0, 2}, 0.035),
      M("c", {3, 0.02, 1}, {2.1, 0.02, 1})};
  const Evaluation ev = Evaluate(Truth(), model, nullptr, EvaluationOptions{});
  ASSERT_EQ(ev.members.size(), 3u);
  const MemberError& x = ev.members[0];
  EXPECT_EQ(x.matched, std::vector<std::string>{"a"});
  ASSERT_TRUE(x.errors);
  EXPECT_NEAR(x.errors->model_length, std::hypot(1.9, 0.02), kTol);
  EXPECT_NEAR(x.errors->length_error, 2.0 - std::hypot(1.9, 0.02), kTol);
  EXPECT_NEAR(x.errors->relative_length_error, x.errors->length_error / 2.0,
              kTol);
  EXPECT_NEAR(x.errors->midpoint_distance, std::hypot(0.05, 0.01), kTol);
  EXPECT_NEAR(x.errors->axis_angle, std::atan2(0.02, 1.9), kTol);
  // x's true midpoint (1, 0, 1) lies 0.9 m along a's axis from a.a: its
  // distance from that axis is 0.9 sin(angle)
  const double x_offset = 0.9 * 0.02 / std::hypot(1.9, 0.02);
  EXPECT_NEAR(x.errors->axis_offset, x_offset, kTol);
  ASSERT_TRUE(ev.members[1].errors && ev.members[2].errors);
  EXPECT_NEAR(ev.members[1].errors->radius_error, 0.005, kTol);
  // a reversed direction (c runs b → a) is the same axis
  EXPECT_NEAR(ev.members[2].errors->axis_angle, 0.0, kTol);
  EXPECT_NEAR(ev.members[2].errors->axis_offset, 0.02, kTol);
  EXPECT_EQ(ev.recall, 1.0);
  EXPECT_EQ(ev.precision, 1.0);
  EXPECT_TRUE(ev.recall_null_reason.empty());
  EXPECT_TRUE(ev.precision_null_reason.empty());
  EXPECT_EQ(ev.split, 0u);
  EXPECT_EQ(ev.merged, 0u);
  // the means are over the three matched members; the largest offset is
  // x2's 20 mm
  ASSERT_TRUE(ev.means);
  EXPECT_TRUE(ev.means_null_reason.empty());
  EXPECT_NEAR(ev.means->mean_length_error, (2.0 - std::hypot(1.9, 0.02)) / 3,
              kTol);
  EXPECT_NEAR(ev.means->mean_radius_error, 0.005 / 3, kTol);
  EXPECT_NEAR(ev.means->mean_axis_offset, (x_offset + 0.02) / 3, kTol);
  EXPECT_NEAR(ev.means->max_axis_offset, 0.02, kTol);
}

TEST(Evaluate, SplitMergedMissingAndFalseMembers) {
  models::Truss truth;
  truth.members = {M("x", {0, 0, 1}, {2, 0, 1}),
                   M("x2", {2.1, 0, 1}, {3.1, 0, 1}),
                   M("z", {4, 0, 0}, {4, 0, 2})};
  const std::vector<models::Member> model = {
      // one member along x and x2 (through the linker between them)
      M("long", {0, 0, 1}, {3.1, 0, 1}),
      // z in two pieces
      M("p", {4, 0, 0}, {4, 0, 0.9}), M("q", {4, 0, 1.0}, {4, 0, 2}),
      // nothing there
      M("ghost", {5, 5, 5}, {6, 5, 5})};
  const Evaluation ev = Evaluate(truth, model, nullptr, EvaluationOptions{});
  EXPECT_EQ(ev.split, 1u);  // z: q, p (longest first)
  EXPECT_EQ(ev.members[2].matched, (std::vector<std::string>{"q", "p"}));
  EXPECT_EQ(ev.merged, 1u);  // long covers x and x2
  EXPECT_EQ(ev.members[0].matched, std::vector<std::string>{"long"});
  EXPECT_TRUE(ev.members[1].matched.empty());  // x2: its model is long's
  // x2 has no error at all, not errors of 0
  EXPECT_FALSE(ev.members[1].errors);
  EXPECT_EQ(ev.members[1].errors_null_reason, "no modelled member matches it");
  EXPECT_EQ(ev.found, 2u);
  ASSERT_TRUE(ev.recall && ev.precision);
  EXPECT_NEAR(*ev.recall, 2.0 / 3.0, kTol);
  EXPECT_NEAR(*ev.precision, 3.0 / 4.0, kTol);
  EXPECT_EQ(ev.unmatched, std::vector<std::string>{"ghost"});
}

TEST(Evaluate, VisibilityComesFromTheCloud) {
  // points only on x's surface: z and x2 are not visible, recall 1 of 1
  PointCloud cloud;
  for (int i = 0; i < 100; ++i) cloud.points.emplace_back(0.02f * i, -0.03f, 1);
  const std::vector<models::Member> model = {M("a", {0, 0, 1}, {2, 0, 1})};
  const Evaluation ev = Evaluate(Truth(), model, &cloud, EvaluationOptions{});
  EXPECT_EQ(ev.visible_members, 1u);
  EXPECT_FALSE(ev.members[1].visible);
  EXPECT_EQ(ev.members[1].errors_null_reason,
            "no modelled member matches it (it is not visible in the cloud)");
  EXPECT_EQ(ev.recall, 1.0);
}

TEST(Evaluate, PointsAtAJointDoNotMakeAMemberVisible) {
  // a joint at each end of x: 40 points on a linker face across x's axis at
  // s = 0.02 m and 40 on another member crossing its axis at s = 1.95 m,
  // all within x's reach (radius + 10 mm). The end margin (0.1 m) leaves
  // them out: x's own surface was never seen
  PointCloud cloud;
  for (int i = 0; i < 40; ++i) {
    const float t = -0.03f + 0.0015f * i;
    cloud.points.emplace_back(0.02f, t, 1 + 0.5f * t);
    cloud.points.emplace_back(1.95f, t, 1 - 0.5f * t);
  }
  EvaluationOptions o;
  Evaluation ev = Evaluate(Truth(), {}, &cloud, o);
  EXPECT_FALSE(ev.members[0].visible);
  // without the margin, the same points made it visible
  o.visible_end_margin = 0;
  ev = Evaluate(Truth(), {}, &cloud, o);
  EXPECT_TRUE(ev.members[0].visible);
  // 30 points on its surface just past the margin make it visible again
  cloud.points.clear();
  for (int i = 0; i < 30; ++i)
    cloud.points.emplace_back(0.101f + 0.001f * i, 0, 1.03f);
  ev = Evaluate(Truth(), {}, &cloud, EvaluationOptions{});
  EXPECT_TRUE(ev.members[0].visible);
  // on a member shorter than 4 margins the margin is a quarter of its
  // length: 30 points at 0.06..0.09 m of a 0.3 m member count
  models::Truss shorty;
  shorty.members = {M("s", {0, 0, 1}, {0.3, 0, 1})};
  cloud.points.clear();
  for (int i = 0; i < 30; ++i)
    cloud.points.emplace_back(0.076f + 0.0005f * i, 0, 1.03f);
  EXPECT_TRUE(
      Evaluate(shorty, {}, &cloud, EvaluationOptions{}).members[0].visible);
  // and 30 at 0.050..0.065 m (within its 0.075 m margin) do not
  for (Eigen::Vector3f& q : cloud.points) q.x() -= 0.026f;
  EXPECT_FALSE(
      Evaluate(shorty, {}, &cloud, EvaluationOptions{}).members[0].visible);
}

TEST(Evaluate, NoVisibleMemberMeansNoRecallNotFullRecall) {
  // a cloud of points far from every member (what a misread file gave):
  // nothing to find, so recall has no value; a modelled member on x still
  // matches it, so precision and the errors are there
  PointCloud cloud;
  for (int i = 0; i < 100; ++i) cloud.points.emplace_back(0.01f * i, 5, 5);
  const std::vector<models::Member> model = {M("a", {0, 0, 1}, {2, 0, 1})};
  const Evaluation ev = Evaluate(Truth(), model, &cloud, EvaluationOptions{});
  EXPECT_EQ(ev.visible_members, 0u);
  EXPECT_FALSE(ev.recall);
  EXPECT_EQ(ev.recall_null_reason,
            "no true member is visible in the cloud: none has 30 points "
            "within 10 mm of its surface, away from its ends by 100 mm");
  EXPECT_EQ(ev.precision, 1.0);
  ASSERT_TRUE(ev.means);
  EXPECT_NEAR(ev.means->mean_length_error, 0.0, kTol);
}

TEST(Evaluate, AnEmptyModelOfAnEmptyCloudHasNoMetricAtAll) {
  // the misread cloud of issue 16: no point, no member; before, it scored
  // recall 100%, precision 100% and 0 mm errors
  const PointCloud cloud;
  const Evaluation ev = Evaluate(Truth(), {}, &cloud, EvaluationOptions{});
  EXPECT_FALSE(ev.recall);
  EXPECT_EQ(
      ev.recall_null_reason,
      "no true member is visible in the cloud: none has 30 points "
      "within 10 mm of its surface, away from its ends by 100 mm; the cloud "
      "is empty");
  EXPECT_FALSE(ev.precision);
  EXPECT_EQ(ev.precision_null_reason, "the model has no members");
  EXPECT_FALSE(ev.means);
  EXPECT_EQ(ev.means_null_reason,
            "no true member was matched: the model has no members");
  for (const MemberError& e : ev.members) EXPECT_FALSE(e.errors) << e.true_id;
}

TEST(Evaluate, AnEmptyModelOfAGoodScanHasRecallZero) {
  // without a cloud every true member counts as visible: finding none of
  // the three is a recall of 0 (a value), while precision has nothing to
  // divide
  const Evaluation ev = Evaluate(Truth(), {}, nullptr, EvaluationOptions{});
  EXPECT_EQ(ev.recall, 0.0);
  EXPECT_TRUE(ev.recall_null_reason.empty());
  EXPECT_FALSE(ev.precision);
  EXPECT_EQ(ev.precision_null_reason, "the model has no members");
  EXPECT_FALSE(ev.means);
}

TEST(Evaluate, NothingMatchedMeansNoErrorsNotZeroErrors) {
  // one modelled member far from every true one: recall and precision are
  // 0 (both have members to count), the errors have no member to average
  const std::vector<models::Member> model = {M("ghost", {5, 5, 5}, {6, 5, 5})};
  const Evaluation ev = Evaluate(Truth(), model, nullptr, EvaluationOptions{});
  EXPECT_EQ(ev.recall, 0.0);
  EXPECT_EQ(ev.precision, 0.0);
  EXPECT_FALSE(ev.means);
  EXPECT_EQ(ev.means_null_reason,
            "no true member was matched: no modelled member is within 10.0 "
            "deg and 50 mm of a true axis");
  // a truth without members: nothing to recall either
  const Evaluation none =
      Evaluate(models::Truss{}, model, nullptr, EvaluationOptions{});
  EXPECT_FALSE(none.recall);
  EXPECT_EQ(none.recall_null_reason, "the truth has no members");
  EXPECT_EQ(none.means_null_reason,
            "no true member was matched: the truth has no members");
}

TEST(SurfaceDistance, KnownGeometry) {
  models::Member m;
  m.a = Eigen::Vector3d(0, 0, 1);
  m.b = Eigen::Vector3d(2, 0, 1);
  m.radius = 0.1;
  // outside the side, inside near the side, inside near an end disc, past
  // an end beside the axis, past an end beyond the radius (to the rim)
  EXPECT_NEAR(CylinderSurfaceDistance({1, 0.3, 1}, m), 0.2, 1e-12);
  EXPECT_NEAR(CylinderSurfaceDistance({1, 0, 1.07}, m), 0.03, 1e-12);
  EXPECT_NEAR(CylinderSurfaceDistance({0.02, 0.05, 1}, m), 0.02, 1e-12);
  EXPECT_NEAR(CylinderSurfaceDistance({2.5, 0.05, 1}, m), 0.5, 1e-12);
  EXPECT_NEAR(CylinderSurfaceDistance({-0.3, 0, 1.5}, m), 0.5, 1e-12);
  models::Linker box;
  box.position = Eigen::Vector3d(1, 1, 1);
  box.size = Eigen::Vector3d(0.1, 0.2, 0.3);
  EXPECT_NEAR(LinkerSurfaceDistance({1.05, 1, 1}, box), 0.05, 1e-12);
  EXPECT_NEAR(LinkerSurfaceDistance({1.4, 1, 1}, box), 0.3, 1e-12);
  EXPECT_NEAR(LinkerSurfaceDistance({1.4, 1.6, 1}, box), 0.5, 1e-12);
  models::Linker ball = box;
  ball.shape = models::LinkerShape::kSphere;
  EXPECT_NEAR(LinkerSurfaceDistance({1, 1, 1.02}, ball), 0.08, 1e-12);
}

TEST(SurfaceDistance, CloudFiguresSplitTheGroundFromTheTruss) {
  models::Truss t;
  models::Member m;
  m.a = Eigen::Vector3d(0, 0, 1);
  m.b = Eigen::Vector3d(2, 0, 1);
  m.radius = 0.1;
  t.members.push_back(m);
  PointCloud cloud;
  // ten points 1..10 mm above the ground, ten 1..10 mm outside the member
  for (int i = 1; i <= 10; ++i) {
    cloud.points.emplace_back(5.0f, 5.0f, 0.001f * i);
    cloud.points.emplace_back(1.0f, 0.0f, 1.1f + 0.001f * i);
  }
  const SurfaceDistances d = CloudSurfaceDistances(t, cloud);
  EXPECT_EQ(d.points, 20u);
  EXPECT_EQ(d.truss_points, 10u);
  // the value at rank ⌊share · n⌋ of the sorted distances (float points)
  EXPECT_NEAR(d.median, 0.006, 1e-6);
  EXPECT_NEAR(d.p90, 0.010, 1e-6);
  ASSERT_TRUE(d.truss_median && d.truss_p90);
  EXPECT_NEAR(*d.truss_median, 0.006, 1e-6);
  EXPECT_NEAR(*d.truss_p90, 0.010, 1e-6);
  EXPECT_THROW(CloudSurfaceDistances(t, PointCloud{}), std::invalid_argument);
}

}  // namespace
}  // namespace climb::tem
