#include "tem/evaluation.h"

#include <gtest/gtest.h>

#include <cmath>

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

TEST(Evaluate, KnownErrors) {
  // x: 0.1 m short and tilted by atan(0.02/1.9); z: exact, radius 5 mm off
  const std::vector<models::Member> model = {
      M("a", {0.1, 0, 1}, {2, 0, 1.02}), M("b", {3, 0, 0}, {3, 0, 2}, 0.035),
      M("c", {3, 0.02, 1}, {2.1, 0.02, 1})};
  const Evaluation ev = Evaluate(Truth(), model, nullptr, EvaluationOptions{});
  ASSERT_EQ(ev.members.size(), 3u);
  const MemberError& x = ev.members[0];
  EXPECT_EQ(x.matched, std::vector<std::string>{"a"});
  EXPECT_NEAR(x.model_length, std::hypot(1.9, 0.02), 1e-12);
  EXPECT_NEAR(x.length_error, 2.0 - std::hypot(1.9, 0.02), 1e-12);
  EXPECT_NEAR(x.relative_length_error, x.length_error / 2.0, 1e-12);
  EXPECT_NEAR(x.midpoint_distance, std::hypot(0.05, 0.01), 1e-12);
  EXPECT_NEAR(x.axis_angle, std::atan2(0.02, 1.9), 1e-12);
  EXPECT_NEAR(ev.members[1].radius_error, 0.005, 1e-12);
  // a reversed direction (c runs b → a) is the same axis
  EXPECT_NEAR(ev.members[2].axis_angle, 0.0, 1e-12);
  EXPECT_EQ(ev.recall, 1.0);
  EXPECT_EQ(ev.precision, 1.0);
  EXPECT_EQ(ev.split, 0u);
  EXPECT_EQ(ev.merged, 0u);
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
  EXPECT_EQ(ev.found, 2u);
  EXPECT_NEAR(ev.recall, 2.0 / 3.0, 1e-12);
  EXPECT_NEAR(ev.precision, 3.0 / 4.0, 1e-12);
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
  EXPECT_EQ(ev.recall, 1.0);
}

}  // namespace
}  // namespace climb::tem
