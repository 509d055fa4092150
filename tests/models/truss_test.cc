#include "models/truss.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace climb::models {
namespace {

Truss TwoPosts() {
  Truss t;
  t.members.push_back({"m0", {0, 0, 0.1}, {0, 0, 1.9}, 0.025});
  t.members.push_back({"m1", {1.4, 0, 0.1}, {1.4, 0, 1.9}, 0.03});
  return t;
}

// Expects ValidateTruss to throw TrussError whose message contains `needle`.
void ExpectInvalid(const Truss& t, const std::string& needle) {
  try {
    ValidateTruss(t);
    FAIL() << "expected TrussError containing '" << needle << "'";
  } catch (const TrussError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos)
        << e.what();
  }
}

TEST(Truss, ValidTrussPasses) { EXPECT_NO_THROW(ValidateTruss(TwoPosts())); }

TEST(Truss, ZeroLengthMemberNamed) {
  Truss t = TwoPosts();
  t.members[1].b = t.members[1].a;
  ExpectInvalid(t, "member 'm1' has length 0");
}

TEST(Truss, NonFiniteMemberNamed) {
  Truss t = TwoPosts();
  t.members[0].a.x() = std::numeric_limits<double>::quiet_NaN();
  ExpectInvalid(t, "member 'm0' has a non-finite end");
}

TEST(Truss, NonPositiveRadiusNamed) {
  Truss t = TwoPosts();
  t.members[0].radius = -0.01;
  ExpectInvalid(t, "member 'm0' has radius -0.01");
  t.members[0].radius = 0.0;
  ExpectInvalid(t, "member 'm0' has radius 0");
}

TEST(Truss, DuplicateIdNamed) {
  Truss t = TwoPosts();
  t.members[1].id = "m0";
  ExpectInvalid(t, "duplicate id 'm0'");
}

TEST(Truss, CrossingMembersAwayFromLinkerRejected) {
  // a horizontal member through the middle of the post: axes 0 m apart
  Truss t = TwoPosts();
  t.members.push_back({"m2", {-0.5, 0, 1.0}, {0.5, 0, 1.0}, 0.02});
  ExpectInvalid(t, "members 'm0' and 'm2' pass through each other");
}

TEST(Truss, MemberCrossingInFrontIsAllowed) {
  // 0.2 m in front of the post: clearance 0.2 − 0.045 > 0
  Truss t = TwoPosts();
  t.members.push_back({"m2", {-0.5, -0.2, 1.0}, {1.9, -0.2, 1.0}, 0.02});
  EXPECT_NO_THROW(ValidateTruss(t));
  // just touching (axes 0.044 m apart < r0 + r2 = 0.045 m) is an overlap
  t.members[2].a.y() = t.members[2].b.y() = -0.044;
  ExpectInvalid(t, "pass through each other");
}

TEST(Truss, MembersMeetingAtLinkerAllowed) {
  // two members whose ends overlap (axes 0.028 m apart < 0.06 m) inside one
  // box linker at the corner
  Truss t;
  t.linkers.push_back({"l0", {0, 0, 1}, LinkerShape::kBox, {0.05, 0.05, 0.05}});
  t.members.push_back({"m0", {0, 0, 0.1}, {0, 0, 0.98}, 0.03});
  t.members.push_back({"m1", {0.02, 0, 1}, {1.2, 0, 1}, 0.03});
  EXPECT_NO_THROW(ValidateTruss(t));
  t.linkers.clear();
  ExpectInvalid(t, "no linker is there");
}

TEST(Truss, ShallowAngleOverlapBeyondTheLinkerRejected) {
  // two members leaving one linker 15° apart overlap until their axes are
  // r1 + r2 = 0.06 m apart, 0.06 / sin 15° = 0.23 m out, past the linker's
  // zone (0.087 + 0.03 = 0.117 m): physically they pass through each other
  Truss t;
  t.linkers.push_back({"l0", {0, 0, 0}, LinkerShape::kBox, {0.05, 0.05, 0.05}});
  const double a = 15.0 * M_PI / 180;
  t.members.push_back({"m0", {0.05, 0, 0}, {1.5, 0, 0}, 0.03});
  t.members.push_back({"m1",
                       {0.05 * std::cos(a), 0.05 * std::sin(a), 0},
                       {1.5 * std::cos(a), 1.5 * std::sin(a), 0},
                       0.03});
  ExpectInvalid(t, "members 'm0' and 'm1' pass through each other");
  // at 60° they separate inside the zone (0.06 / sin 60° = 0.07 m)
  const double b = 60.0 * M_PI / 180;
  t.members[1].a = Eigen::Vector3d(0.05 * std::cos(b), 0.05 * std::sin(b), 0);
  t.members[1].b = Eigen::Vector3d(1.5 * std::cos(b), 1.5 * std::sin(b), 0);
  EXPECT_NO_THROW(ValidateTruss(t));
}

TEST(Linker, SurfacePointOfBoxAndSphere) {
  const Linker box{"l", {1, 2, 3}, LinkerShape::kBox, {0.05, 0.1, 0.2}};
  // along +x the face is at 0.05; along a diagonal the first face reached
  EXPECT_TRUE(
      box.SurfacePoint({1, 0, 0}).isApprox(Eigen::Vector3d(1.05, 2, 3)));
  const Eigen::Vector3d p = box.SurfacePoint({1, 1, 0});
  EXPECT_NEAR(p.x(), 1.05, 1e-12);
  EXPECT_NEAR(p.y(), 2.05, 1e-12);
  const Linker sphere{"s", {0, 0, 0}, LinkerShape::kSphere, {0.04, 0.04, 0.04}};
  EXPECT_NEAR(sphere.SurfacePoint({0, 3, 4}).norm(), 0.04, 1e-15);
}

TEST(SegmentDistance, KnownConfigurations) {
  // skew perpendicular segments 0.3 apart; parallel overlapping; disjoint ends
  double s, t;
  EXPECT_NEAR(
      SegmentDistance({-1, 0, 0}, {1, 0, 0}, {0, -1, 0.3}, {0, 1, 0.3}, &s, &t),
      0.3, 1e-15);
  EXPECT_NEAR(s, 0.5, 1e-15);
  EXPECT_NEAR(t, 0.5, 1e-15);
  EXPECT_NEAR(SegmentDistance({0, 0, 0}, {1, 0, 0}, {0.5, 0.2, 0}, {2, 0.2, 0}),
              0.2, 1e-15);
  EXPECT_NEAR(SegmentDistance({0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {3, 0, 0}), 1.0,
              1e-15);
}

TEST(DistanceToAxis, IsSegmentDistanceFromAPoint) {
  const Member m{"m", {0, 0, 1}, {2, 0, 1}, 0.03};
  // beside the middle: 0.4 off the axis, 0.5 along it
  double s = -1;
  EXPECT_NEAR(DistanceToAxis({0.5, 0.4, 1}, m, &s), 0.4, 1e-15);
  EXPECT_NEAR(s, 0.5, 1e-15);
  // beyond end b: the distance to b, s clamped to the length
  EXPECT_NEAR(DistanceToAxis({3, 0, 1}, m, &s), 1.0, 1e-15);
  EXPECT_EQ(s, 2.0);
  // the same bits as SegmentDistance with the point as the first segment
  const Eigen::Vector3d p(0.3, -0.7, 1.9);
  EXPECT_EQ(DistanceToAxis(p, m), SegmentDistance(p, p, m.a, m.b));
}

TEST(GraspFrame, AxesFollowConvention) {
  const Member horizontal{"h", {0, 0, 1}, {2, 0, 1}, 0.03};
  // angle 0: z up (world +z off the axis); x along a → b; right-handed
  const Eigen::Isometry3d X0 = GraspFrame(horizontal, 0.5, 0.0);
  EXPECT_TRUE(X0.translation().isApprox(Eigen::Vector3d(0.5, 0, 1)));
  EXPECT_TRUE(X0.linear().col(0).isApprox(Eigen::Vector3d::UnitX()));
  EXPECT_TRUE(X0.linear().col(2).isApprox(Eigen::Vector3d::UnitZ()));
  EXPECT_NEAR(X0.linear().determinant(), 1.0, 1e-12);
  // angle π/2 turns z around the axis to x × e0 = −y
  const Eigen::Isometry3d X1 = GraspFrame(horizontal, 0.5, M_PI / 2);
  EXPECT_TRUE(X1.linear().col(2).isApprox(-Eigen::Vector3d::UnitY(), 1e-12));
  // vertical member: angle 0 points along world +x
  const Member vertical{"v", {0, 0, 0}, {0, 0, 2}, 0.03};
  EXPECT_TRUE(GraspFrame(vertical, 1.0, 0.0)
                  .linear()
                  .col(2)
                  .isApprox(Eigen::Vector3d::UnitX()));
}

TEST(TrussJson, RoundTripIsExact) {
  Truss t = TwoPosts();
  t.linkers.push_back(
      {"l0", {0, 0, 2.0}, LinkerShape::kBox, {0.05, 0.05, 0.1}});
  t.linkers.push_back(
      {"l1", {1.4, 0, 2.0}, LinkerShape::kSphere, {0.06, 0.06, 0.06}});
  t.ground_height = -0.25;
  const std::string json = TrussToJson(t);
  const Truss r = TrussFromJson(json, "mem.json");
  ASSERT_EQ(r.members.size(), 2u);
  ASSERT_EQ(r.linkers.size(), 2u);
  EXPECT_EQ(r.members[1].id, "m1");
  EXPECT_EQ(r.members[1].b, t.members[1].b);
  EXPECT_EQ(r.members[1].radius, 0.03);
  EXPECT_EQ(r.linkers[1].shape, LinkerShape::kSphere);
  EXPECT_EQ(r.linkers[1].size.x(), 0.06);
  EXPECT_EQ(r.ground_height, -0.25);
  // writing the read truss again gives the same bytes
  EXPECT_EQ(TrussToJson(r), json);
}

TEST(TrussJson, BadInputNamesSourceAndField) {
  auto message = [](const std::string& text) {
    try {
      TrussFromJson(text, "in.json");
    } catch (const TrussError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("{\"members\": [").find("in.json: not valid JSON"),
            std::string::npos);
  EXPECT_NE(
      message(R"({"members": [], "colour": 1})").find("unknown key 'colour'"),
      std::string::npos);
  EXPECT_NE(
      message(
          R"({"members": [{"id": "m", "a": [0,0], "b": [0,0,1], "radius": 0.1}]})")
          .find("members[0].a: expected [x, y, z]"),
      std::string::npos);
  EXPECT_NE(
      message(
          R"({"members": [{"id": "m", "a": [0,0,0], "b": [0,0,1], "radius": -1}]})")
          .find("in.json: member 'm' has radius -1"),
      std::string::npos);
  EXPECT_NE(message(R"({"linkers": []})").find("missing key 'members'"),
            std::string::npos);
  // found by fuzzing (tests/fuzz/corpus/truss_fuzz/regress-*): a number
  // beyond double's range is nlohmann's out_of_range, not a parse_error,
  // and escaped TrussFromJson as such
  EXPECT_NE(message(R"({"members": [], "ground_height": 1e400})")
                .find("in.json: not valid JSON: [json.exception.out_of_range."
                      "406] number overflow parsing '1e400'"),
            std::string::npos);
}

}  // namespace
}  // namespace climb::models
