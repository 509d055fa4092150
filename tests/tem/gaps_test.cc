#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "tem/modelling.h"

namespace climb::tem {
namespace {

// projections every `step` metres from `from` to `to` (inclusive)
std::vector<double> Uniform(double from, double to, double step) {
  std::vector<double> d;
  for (double x = from; x <= to + 1e-12; x += step) d.push_back(x);
  return d;
}

constexpr double kEps = 0.5, kMinGap = 0.01;

TEST(GapEndpoint, UniformPointsToTheBoxEndGoOn) {
  // a member that fills the whole 1 m box: no gap, the end is the last
  // point and the next box must be slid
  const GapEndpoint e =
      FindGapEndpoint(Uniform(0.005, 1.0, 0.005), kEps, kMinGap, 1.0);
  EXPECT_NEAR(e.distance, 1.0, 1e-9);
  EXPECT_TRUE(e.reached_box_end);
}

TEST(GapEndpoint, UniformPointsEndingInsideTheBoxStop) {
  const GapEndpoint e =
      FindGapEndpoint(Uniform(0.005, 0.4, 0.005), kEps, kMinGap, 1.0);
  EXPECT_NEAR(e.distance, 0.4, 1e-9);
  EXPECT_FALSE(e.reached_box_end);
  EXPECT_NEAR(e.g_max, 0.005, 1e-9);
}

TEST(GapEndpoint, OneGapEndsTheMember) {
  // member to 0.3 m, 0.25 m of nothing, then another object to 1 m
  std::vector<double> d = Uniform(0.005, 0.3, 0.005);
  for (double x : Uniform(0.55, 1.0, 0.005)) d.push_back(x);
  const GapEndpoint e = FindGapEndpoint(d, kEps, kMinGap, 1.0);
  EXPECT_NEAR(e.distance, 0.3, 1e-9);
  EXPECT_FALSE(e.reached_box_end);
  EXPECT_NEAR(e.g_max, 0.25, 1e-9);
  EXPECT_NEAR(e.g_min, 0.005, 1e-9);
}

TEST(GapEndpoint, SeveralGaps) {
  // gaps of 0.06 (occlusion), 0.3 (the end) and 0.2
  std::vector<double> d = Uniform(0.005, 0.2, 0.005);
  for (double x : Uniform(0.26, 0.5, 0.005)) d.push_back(x);
  for (double x : Uniform(0.8, 0.9, 0.005)) d.push_back(x);
  for (double x : Uniform(1.1, 1.2, 0.005)) d.push_back(x);
  // once: with ε = 0.5 the threshold is 0.15, the occlusion is bridged and
  // the end is before the largest gap, at 0.5
  const GapEndpoint once = FindGapEndpoint(d, kEps, kMinGap, 1.2, false);
  EXPECT_NEAR(once.distance, 0.5, 1e-9);
  EXPECT_NEAR(once.g_max, 0.3, 1e-9);
  // a small ε (threshold 0.03) stops at the occlusion
  EXPECT_NEAR(FindGapEndpoint(d, 0.1, kMinGap, 1.2, false).distance, 0.2, 1e-9);
  // repeated, the rule cuts again before 0.5 (G_max 0.06 there)
  EXPECT_NEAR(FindGapEndpoint(d, kEps, kMinGap, 1.2, true).distance, 0.2, 1e-9);
}

TEST(GapEndpoint, SparseTrailBeforeAFarObject) {
  // the member to 0.3, a trail of points 15 mm apart to 0.42, then 0.4 m
  // of nothing and an object: once, the trail is bridged (threshold 0.2);
  // repeated, the trail's first 15 mm gap ends the member
  std::vector<double> d = Uniform(0.001, 0.3, 0.001);
  for (double x : Uniform(0.315, 0.42, 0.015)) d.push_back(x);
  for (double x : Uniform(0.82, 1.0, 0.005)) d.push_back(x);
  EXPECT_NEAR(FindGapEndpoint(d, kEps, kMinGap, 1.0, false).distance, 0.42,
              1e-9);
  EXPECT_NEAR(FindGapEndpoint(d, kEps, kMinGap, 1.0, true).distance, 0.3, 1e-9);
}

TEST(GapEndpoint, AGapRightAtTheEndKeepsTheEnd) {
  // the first point is 0.5 m past e: the member ended at e
  const GapEndpoint e =
      FindGapEndpoint(Uniform(0.5, 0.6, 0.005), kEps, kMinGap, 1.0);
  EXPECT_DOUBLE_EQ(e.distance, 0.0);
  EXPECT_FALSE(e.reached_box_end);
}

TEST(GapEndpoint, DuplicatesAndUnsortedInputAreHandled) {
  // every projection twice (G_min would be 0), shuffled
  std::vector<double> d = Uniform(0.005, 0.3, 0.005);
  const std::vector<double> copy = d;
  d.insert(d.end(), copy.begin(), copy.end());
  std::mt19937 rng(3);
  std::shuffle(d.begin(), d.end(), rng);
  const GapEndpoint e = FindGapEndpoint(d, kEps, kMinGap, 1.0);
  EXPECT_NEAR(e.distance, 0.3, 1e-9);
  EXPECT_NEAR(e.g_min, 0.005, 1e-9);  // the smallest non-zero gap
  // all points at e: G_min has no non-zero value; nothing to extend
  const GapEndpoint z = FindGapEndpoint({0, 0, 0}, kEps, kMinGap, 1.0);
  EXPECT_DOUBLE_EQ(z.distance, 0.0);
  EXPECT_FALSE(z.reached_box_end);
  EXPECT_DOUBLE_EQ(z.g_min, 0.0);
}

TEST(GapEndpoint, EmptyBoxKeepsTheEnd) {
  const GapEndpoint e = FindGapEndpoint({}, kEps, kMinGap, 1.0);
  EXPECT_DOUBLE_EQ(e.distance, 0.0);
  EXPECT_FALSE(e.reached_box_end);
}

TEST(GapEndpoint, SpacingJitterIsNeverAnEnd) {
  // random spacing up to 8 mm (< min_gap) over the whole box
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> step(0.0, 0.008);
  std::vector<double> d;
  for (double x = 0; x < 1.0;) {
    x += step(rng);
    if (x <= 1.0) d.push_back(x);
  }
  const GapEndpoint e = FindGapEndpoint(d, kEps, kMinGap, 1.0);
  EXPECT_GT(e.distance, 0.99);
  EXPECT_TRUE(e.reached_box_end);
}

models::Member M(const std::string& id, Eigen::Vector3d a, Eigen::Vector3d b,
                 double r = 0.03) {
  models::Member m;
  m.id = id;
  m.a = a;
  m.b = b;
  m.radius = r;
  return m;
}

TEST(MergeMembers, PiecesOnOneAxisBecomeOne) {
  TemOptions o;
  // two overlapping pieces and one 3 cm further on, along x, 5 mm apart
  const std::vector<models::Member> pieces = {
      M("p", {0, 0, 1}, {0.6, 0, 1}), M("q", {0.5, 0.005, 1}, {1.0, 0.005, 1}),
      M("r", {1.03, 0, 1}, {1.5, 0, 1})};
  std::vector<std::vector<size_t>> from;
  const auto merged = MergeMembers(pieces, o, &from);
  ASSERT_EQ(merged.size(), 1u);
  EXPECT_EQ(from[0], (std::vector<size_t>{0, 1, 2}));
  // the union spans 0 .. 1.5 m (endpoints within the 5 mm offset)
  EXPECT_NEAR(merged[0].Length(), 1.5, 1e-3);
  EXPECT_NEAR(std::min(merged[0].a.x(), merged[0].b.x()), 0.0, 1e-3);
}

TEST(MergeMembers, AShortPieceTiltedOnALongMemberMergesIntoIt) {
  TemOptions o;
  // a 1.7 m member and a 0.7 m piece of it 9 mm off, reversed and tilted by
  // 2.5°: the piece's line passes 1.1·sin 2.5° = 48 mm from the member's far
  // end (beyond merge_distance, so the paper's criterion alone keeps them
  // apart), but its own ends lie within √(15² + 9²) = 18 mm of the
  // member's line
  const double tilt = 2.5 * M_PI / 180;
  const Eigen::Vector3d c(0.6, 0.009, 1);
  const Eigen::Vector3d u(std::cos(tilt), 0, std::sin(tilt));
  const std::vector<models::Member> pieces = {
      M("long", {0, 0, 1}, {1.7, 0, 1}),
      M("piece", c + 0.35 * u, c - 0.35 * u)};
  EXPECT_FALSE(AxesCoincide(pieces[0], pieces[1], o.merge_distance));
  const auto merged = MergeMembers(pieces, o);
  ASSERT_EQ(merged.size(), 1u);
  EXPECT_NEAR(merged[0].Length(), 1.7, 0.01);
}

TEST(MergeMembers, CollinearMembersAcrossALinkerStayApart) {
  TemOptions o;
  // a 10 cm linker between them: the gap is above merge_gap (8 cm)
  const std::vector<models::Member> rails = {M("p", {0, 0, 0}, {0, 0, 1}),
                                             M("q", {0, 0, 1.1}, {0, 0, 2})};
  EXPECT_EQ(MergeMembers(rails, o).size(), 2u);
  // parallel members 10 cm apart and crossing members never merge
  const std::vector<models::Member> others = {
      M("p", {0, 0, 0}, {1, 0, 0}), M("q", {0, 0.1, 0}, {1, 0.1, 0}),
      M("r", {0.5, -0.5, 0}, {0.5, 0.5, 0})};
  EXPECT_EQ(MergeMembers(others, o).size(), 3u);
}

TEST(MergeMembers, IsIdempotent) {
  TemOptions o;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-0.01, 0.01);
  // pieces of three members, in shuffled order, with small offsets
  std::vector<models::Member> pieces;
  for (int k = 0; k < 3; ++k) {
    for (int j = 0; j < 4; ++j) {
      const Eigen::Vector3d dir = Eigen::Vector3d::Unit(k);
      const Eigen::Vector3d off = Eigen::Vector3d(u(rng), u(rng), u(rng)) * 0.5;
      pieces.push_back(M(
          "x", 0.5 * Eigen::Vector3d::Unit((k + 1) % 3) + dir * (0.3 * j) + off,
          0.5 * Eigen::Vector3d::Unit((k + 1) % 3) + dir * (0.3 * j + 0.32) +
              off));
    }
  }
  std::shuffle(pieces.begin(), pieces.end(), rng);
  const auto once = MergeMembers(pieces, o);
  const auto twice = MergeMembers(once, o);
  ASSERT_EQ(once.size(), 3u);
  ASSERT_EQ(twice.size(), once.size());
  for (size_t i = 0; i < once.size(); ++i) {
    EXPECT_TRUE(once[i].a.isApprox(twice[i].a, 1e-12));
    EXPECT_TRUE(once[i].b.isApprox(twice[i].b, 1e-12));
    EXPECT_DOUBLE_EQ(once[i].radius, twice[i].radius);
  }
}

TEST(DropJointPieces, APieceAcrossAJointGoesAMemberFromItStays) {
  // a corner of two 1 m members meeting at (1, 0, 1); a 0.3 m piece across
  // the corner, tilted as the ones the shipped trusses left (both its ends
  // within 0.2 m of the corner, so within the default 0.4 m reach); a
  // 0.5 m member from the corner (its far end 0.5 m out, beyond the reach);
  // and a 0.3 m member far from every end (no joint there)
  const Eigen::Vector3d corner(1, 0, 1);
  const std::vector<models::Member> members = {
      M("x", {0, 0, 1}, corner), M("z", corner, {1, 0, 2}),
      M("piece", corner + Eigen::Vector3d(-0.15, 0.02, -0.05),
        corner + Eigen::Vector3d(0.03, 0.0, 0.19)),
      M("stub", corner, corner + Eigen::Vector3d(0, 0.5, 0)),
      M("far", {3, 3, 1}, {3.3, 3, 1})};
  TemOptions o;
  std::vector<size_t> kept;
  const auto out = DropJointPieces(members, o.joint_reach, &kept);
  EXPECT_EQ(kept, (std::vector<size_t>{0, 1, 3, 4}));
  ASSERT_EQ(out.size(), 4u);
  EXPECT_EQ(out[2].id, "stub");
  // a reach below the piece's farther end (0.19 m from the corner) keeps
  // it; 0 is off
  EXPECT_EQ(DropJointPieces(members, 0.18).size(), 5u);
  EXPECT_EQ(DropJointPieces(members, 0.0).size(), 5u);
  // within the reach of each other's ends, two short members both go: the
  // test is against every other member, whatever the order
  const std::vector<models::Member> pair = {M("p", {0, 0, 0}, {0.3, 0, 0}),
                                            M("q", {0.3, 0, 0}, {0.3, 0.3, 0})};
  EXPECT_TRUE(DropJointPieces(pair, 0.4).empty());
}

TEST(Doubles, AMemberAlongsideALongerOneWithinTheirRadiiIsADouble) {
  // a 1.4 m member (r 23 mm) and a 0.56 m one (r 30 mm) beside it, as
  // girder's seed-2 model had them: the radii sum to 53 mm
  const models::Member longer = M("l", {0, 0, 1}, {1.4, 0, 1}, 0.023);
  const auto beside = [](double off, double from, double to) {
    return M("s", {from, off, 1}, {to, off, 1}, 0.030);
  };
  EXPECT_TRUE(Doubles(beside(0.050, 0.4, 0.96), longer));
  // farther apart than the radii: two members, side by side
  EXPECT_FALSE(Doubles(beside(0.056, 0.4, 0.96), longer));
  // tilted: one end within the radii, the other beyond
  EXPECT_FALSE(Doubles(M("t", {0.4, 0.02, 1}, {0.96, 0.09, 1}, 0.03), longer));
  // less than half of it along the longer one's span
  EXPECT_FALSE(Doubles(beside(0.0, 1.15, 1.75), longer));
  // collinear and end to end at a linker, their ends 2 cm into each other
  EXPECT_FALSE(Doubles(beside(0.006, 1.38, 2.8), longer));
  // more than half along the span (0.4 of 0.6 m), on the axis
  EXPECT_TRUE(Doubles(beside(0.0, 1.0, 1.6), longer));
}

TEST(SplitAtJoints, AMemberThroughAJointIsCutThereAndNowhereElse) {
  // a ladder's rail modelled as one member through the linkers of two rungs
  // (at z 1.15 and 2.15), whose ends stop 70 mm from the rail's axis, one
  // rung given in each direction: the rail is three members, each ending
  // 70 mm short of a joint
  const std::vector<models::Member> ladder = {
      M("rail", {0, 0, 0.2}, {0, 0, 3.1}),
      M("rung1", {0.07, 0, 1.15}, {0.93, 0, 1.15}, 0.025),
      M("rung2", {0.93, 0, 2.15}, {0.07, 0, 2.15}, 0.025)};
  TemOptions o;
  std::vector<size_t> from;
  const auto out =
      SplitAtJoints(ladder, o.split_distance, o.joint_reach, &from);
  EXPECT_EQ(from, (std::vector<size_t>{0, 0, 0, 1, 2}));
  ASSERT_EQ(out.size(), 5u);
  const double zs[3][2] = {{0.2, 1.08}, {1.22, 2.08}, {2.22, 3.1}};
  for (int k = 0; k < 3; ++k) {
    EXPECT_TRUE(out[k].a.isApprox(Eigen::Vector3d(0, 0, zs[k][0]), 1e-12));
    EXPECT_TRUE(out[k].b.isApprox(Eigen::Vector3d(0, 0, zs[k][1]), 1e-12));
    EXPECT_EQ(out[k].id, "rail");
    EXPECT_DOUBLE_EQ(out[k].radius, 0.03);
  }
  // girder's end post and the vertical above it, merged across a linker no
  // wider than they are, cut where the bottom chord ends 50 mm from their
  // axis: at the true ends, 1.6 and 1.7
  const auto girder =
      SplitAtJoints({M("post", {3, 0, 0.12}, {3, 0, 2.9}),
                     M("chord", {1.55, 0, 1.65}, {2.95, 0, 1.65}, 0.025)},
                    o.split_distance, o.joint_reach);
  ASSERT_EQ(girder.size(), 3u);
  EXPECT_NEAR(girder[0].b.z(), 1.6, 1e-12);
  EXPECT_NEAR(girder[1].a.z(), 1.7, 1e-12);
}

TEST(SplitAtJoints, NoJointNoCut) {
  const models::Member rail = M("rail", {0, 0, 0.2}, {0, 0, 3.1});
  TemOptions o;
  const auto uncut = [&](const models::Member& other) {
    return SplitAtJoints({rail, other}, o.split_distance, o.joint_reach)
               .size() == 2;
  };
  // the rung of the test above ending 10 mm beyond split_distance
  EXPECT_TRUE(uncut(M("far", {0.13, 0, 1.15}, {0.93, 0, 1.15}, 0.025)));
  // its axis passing 1 mm wider than the two radii (55 mm) beside the rail's
  EXPECT_TRUE(
      uncut(M("beside", {0.07, 0.056, 1.15}, {0.93, 0.056, 1.15}, 0.025)));
  EXPECT_FALSE(
      uncut(M("near", {0.07, 0.054, 1.15}, {0.93, 0.054, 1.15}, 0.025)));
  // crossing the axis, so not ending at a joint there
  EXPECT_TRUE(uncut(M("across", {-0.5, 0, 1.15}, {0.5, 0, 1.15}, 0.025)));
  // 20 degrees off the rail (under the 30 allowed), ending at its axis
  const Eigen::Vector3d tilt(std::sin(0.35), 0, std::cos(0.35));
  EXPECT_TRUE(uncut(M("tilted", Eigen::Vector3d(0, 0, 1.15) + 0.07 * tilt,
                      Eigen::Vector3d(0, 0, 1.15) + 0.9 * tilt)));
  // a joint 0.3 m from the rail's end: the part would be shorter than
  // joint_reach (a piece of a joint), so the rail stays whole
  EXPECT_TRUE(uncut(M("low", {0.07, 0, 0.57}, {0.93, 0, 0.57}, 0.025)));
  EXPECT_FALSE(uncut(M("higher", {0.07, 0, 0.7}, {0.93, 0, 0.7}, 0.025)));
  // 0 is off
  EXPECT_EQ(SplitAtJoints({rail, M("rung", {0.07, 0, 1.15}, {0.93, 0, 1.15})},
                          0.0, o.joint_reach)
                .size(),
            2u);
}

}  // namespace
}  // namespace climb::tem
