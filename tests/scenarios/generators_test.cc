#include "scenarios/generators.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "models/climbot.h"
#include "models/truss.h"

namespace climb::scenarios {
namespace {

// the index of the box linker whose surface `p_W` lies on, or -1; a point on
// a box surface has max-norm distance from the centre equal to the half size
// (1e-9: a few ulps of the surface-point arithmetic on metre-sized values)
int LinkerAt(const models::Truss& truss, const Eigen::Vector3d& p_W) {
  for (size_t k = 0; k < truss.linkers.size(); ++k) {
    const models::Linker& l = truss.linkers[k];
    const Eigen::Vector3d d =
        (p_W - l.position).cwiseAbs().cwiseQuotient(l.size);
    if (std::abs(d.maxCoeff() - 1.0) < 1e-9) return static_cast<int>(k);
  }
  return -1;
}

// checks every generator promises: valid, member lengths 0.8–2.5 m, radii in
// [radius_min, radius_max], both ends on a linker surface, no member twice,
// linkers 0.1 m above the ground, and the member graph (members sharing a
// linker) connected
void ExpectWellFormed(const models::Truss& truss, const GeneratorParams& p) {
  ASSERT_NO_THROW(models::ValidateTruss(truss));
  std::vector<std::pair<int, int>> ends;
  for (const models::Member& m : truss.members) {
    EXPECT_GE(m.Length(), 0.8 - 1e-12) << m.id;
    EXPECT_LE(m.Length(), 2.5 + 1e-12) << m.id;
    EXPECT_GE(m.radius, p.radius_min) << m.id;
    EXPECT_LE(m.radius, p.radius_max) << m.id;
    const int a = LinkerAt(truss, m.a), b = LinkerAt(truss, m.b);
    ASSERT_GE(a, 0) << m.id << " end a is on no linker";
    ASSERT_GE(b, 0) << m.id << " end b is on no linker";
    EXPECT_NE(a, b) << m.id;
    ends.emplace_back(std::min(a, b), std::max(a, b));
  }
  const std::set<std::pair<int, int>> distinct(ends.begin(), ends.end());
  EXPECT_EQ(distinct.size(), ends.size())
      << "two members join the same linkers";
  for (const models::Linker& l : truss.linkers) {
    EXPECT_EQ(l.shape, models::LinkerShape::kBox);
    EXPECT_GE(l.position.z() - l.size.z(), 0.1 - 1e-12) << l.id;
  }

  // flood the member graph from the first member
  std::vector<bool> reached(truss.members.size(), false);
  std::vector<size_t> open{0};
  reached[0] = true;
  while (!open.empty()) {
    const size_t i = open.back();
    open.pop_back();
    for (size_t j = 0; j < truss.members.size(); ++j) {
      const bool shared =
          ends[i].first == ends[j].first || ends[i].first == ends[j].second ||
          ends[i].second == ends[j].first || ends[i].second == ends[j].second;
      if (!reached[j] && shared) {
        reached[j] = true;
        open.push_back(j);
      }
    }
  }
  EXPECT_EQ(std::count(reached.begin(), reached.end(), true),
            static_cast<long>(truss.members.size()))
      << "the member graph is not connected";
}

GeneratorParams Random(int members, std::uint64_t seed) {
  GeneratorParams p;
  p.type = "random";
  p.members = members;
  p.seed = seed;
  return p;
}

// the parameter a bad GeneratorParams is blamed on
std::string BadParam(const GeneratorParams& p) {
  try {
    GenerateTruss(p);
  } catch (const GeneratorError& e) {
    EXPECT_EQ(
        std::string(e.what()).rfind("GenerateTruss: " + e.param() + ": ", 0),
        0u)
        << e.what();
    return e.param();
  }
  ADD_FAILURE() << "no GeneratorError for type " << p.type;
  return "";
}

// ------------------------------------------------------------- random ----

TEST(GenerateTruss, RandomIsDeterministicPerSeed) {
  const std::string a = models::TrussToJson(GenerateTruss(Random(12, 7)));
  EXPECT_EQ(a, models::TrussToJson(GenerateTruss(Random(12, 7))));
  EXPECT_NE(a, models::TrussToJson(GenerateTruss(Random(12, 8))));
}

TEST(GenerateTruss, RandomHasExactMemberCountAndIds) {
  for (int n : {1, 2, 12, 40}) {
    SCOPED_TRACE(n);
    const models::Truss truss = GenerateTruss(Random(n, 3));
    ASSERT_EQ(truss.members.size(), static_cast<size_t>(n));
    for (int i = 0; i < n; ++i)
      EXPECT_EQ(truss.members[i].id, "m" + std::to_string(i));
    EXPECT_EQ(truss.linkers.front().id, "l0");
  }
}

TEST(GenerateTruss, RandomTrussesAreWellFormedOverManySeeds) {
  // property test over fixed seeds and the corners of the parameter ranges
  for (std::uint64_t seed = 1; seed <= 15; ++seed) {
    for (double spacing : {1.0, 1.3, 2.4}) {
      SCOPED_TRACE(::testing::Message()
                   << "seed " << seed << " spacing " << spacing);
      GeneratorParams p = Random(30, seed);
      p.spacing = spacing;
      p.jitter = seed % 2 ? 0.2 : 0.0;
      p.radius_min = 0.02;
      p.radius_max = 0.04;
      const models::Truss truss = GenerateTruss(p);
      ASSERT_EQ(truss.members.size(), 30u);
      ExpectWellFormed(truss, p);
    }
  }
}

TEST(GenerateTruss, RandomReachesFiveHundredMembers) {
  const GeneratorParams p = Random(500, 1);
  const models::Truss truss = GenerateTruss(p);
  EXPECT_EQ(truss.members.size(), 500u);
  ExpectWellFormed(truss, p);
}

TEST(GenerateTruss, RandomDrawsRadiiAcrossTheRange) {
  GeneratorParams p = Random(200, 5);
  const models::Truss truss = GenerateTruss(p);
  double lo = 1, hi = 0;
  for (const auto& m : truss.members) {
    lo = std::min(lo, m.radius);
    hi = std::max(hi, m.radius);
  }
  // 200 uniform draws over 13 mm leave gaps of ~0.1 mm at the ends; 1 mm is
  // a loose bound that still fails for a constant or clipped radius
  EXPECT_LT(lo, p.radius_min + 0.001);
  EXPECT_GT(hi, p.radius_max - 0.001);
}

TEST(GenerateTruss, RandomRejectsBadParameters) {
  GeneratorParams p = Random(0, 1);
  EXPECT_EQ(BadParam(p), "members");
  p.members = 501;
  EXPECT_EQ(BadParam(p), "members");
  p = Random(10, 1);
  p.spacing = 0.9;
  EXPECT_EQ(BadParam(p), "spacing");
  p = Random(10, 1);
  p.jitter = -0.1;
  EXPECT_EQ(BadParam(p), "jitter");
  // poles the gripper cannot hold (40–80 mm diameter)
  p = Random(10, 1);
  p.radius_min = 0.01;
  EXPECT_EQ(BadParam(p), "radius_min");
  p = Random(10, 1);
  p.radius_max = 0.045;
  EXPECT_EQ(BadParam(p), "radius_max");
  p = Random(10, 1);
  p.radius_min = 0.03;
  p.radius_max = 0.025;
  EXPECT_EQ(BadParam(p), "radius_max");
  p = Random(10, 1);
  p.linker_half_size = 0.03;  // thinner than a 0.035 m pole
  EXPECT_EQ(BadParam(p), "linker_half_size");
  p = Random(10, 1);
  p.radius_min = std::nan("");
  EXPECT_EQ(BadParam(p), "radius_min");
  p = Random(10, 1);
  p.type = "pyramid";
  EXPECT_EQ(BadParam(p), "type");
}

// ------------------------------------------------------------- ladder ----

TEST(GenerateTruss, LadderHasRungsAndSplitRails) {
  GeneratorParams p;
  p.type = "ladder";
  p.height = 4.0;
  p.rungs = 4;
  p.width = 1.2;
  const models::Truss truss = GenerateTruss(p);
  // rungs, plus two rails of `rungs` segments; linkers at the feet and rungs
  EXPECT_EQ(truss.members.size(), 3u * p.rungs);
  EXPECT_EQ(truss.linkers.size(), 2u * (p.rungs + 1));
  ExpectWellFormed(truss, p);
  for (int k = 0; k < p.rungs; ++k) {
    const models::Member& rung = truss.MemberById("rung" + std::to_string(k));
    const models::Member& left = truss.MemberById("left" + std::to_string(k));
    // axis-aligned members end exactly one half size inside the centres
    EXPECT_NEAR(rung.Length(), p.width - 2 * p.linker_half_size, 1e-12);
    EXPECT_NEAR(left.Length(), p.height / p.rungs - 2 * p.linker_half_size,
                1e-12);
    EXPECT_NEAR(std::abs(rung.Direction().x()), 1.0, 1e-12);
    EXPECT_NEAR(left.Direction().z(), 1.0, 1e-12);
    EXPECT_NEAR(left.a.x(), -0.5 * p.width, 1e-12);
  }
  // the top rung is at the top of the rails
  EXPECT_NEAR(truss.MemberById("rung3").a.z(),
              truss.MemberById("left3").b.z() + p.linker_half_size, 1e-12);
}

TEST(GenerateTruss, LadderRejectsMembersOutsideTheLengthRange) {
  GeneratorParams p;
  p.type = "ladder";
  p.rungs = 4;  // 3 m / 4 = 0.75 m between linkers, 0.65 m rail segments
  EXPECT_EQ(BadParam(p), "height");
  p = GeneratorParams{};
  p.type = "ladder";
  p.width = 0.85;  // 0.75 m rungs
  EXPECT_EQ(BadParam(p), "width");
  p = GeneratorParams{};
  p.type = "ladder";
  p.rungs = 1;  // a single 2.9 m rail segment
  EXPECT_EQ(BadParam(p), "height");
  p.rungs = 0;
  EXPECT_EQ(BadParam(p), "rungs");
}

// ------------------------------------------------------- scaffold bay ----

TEST(GenerateTruss, ScaffoldBayHasStandardsLedgersTransomsAndBrace) {
  for (int lifts : {1, 3}) {
    SCOPED_TRACE(lifts);
    GeneratorParams p;
    p.type = "scaffold_bay";
    p.lifts = lifts;
    const models::Truss truss = GenerateTruss(p);
    // per lift: 4 standards, 2 ledgers, 2 transoms; one brace
    EXPECT_EQ(truss.members.size(), 8u * lifts + 1);
    EXPECT_EQ(truss.linkers.size(), 4u * (lifts + 1));
    ExpectWellFormed(truss, p);
    EXPECT_NEAR(truss.MemberById("standard2_0").Length(),
                p.lift_height - 2 * p.linker_half_size, 1e-12);
    EXPECT_NEAR(truss.MemberById("ledger1_0").Length(),
                p.bay_length - 2 * p.linker_half_size, 1e-12);
    EXPECT_NEAR(truss.MemberById("transom0_0").Length(),
                p.bay_width - 2 * p.linker_half_size, 1e-12);
    // the brace lies in the front (−y) long face and rises one lift
    const models::Member& brace = truss.MemberById("brace");
    EXPECT_NEAR(brace.a.y(), -0.5 * p.bay_width, 1e-12);
    EXPECT_NEAR(brace.b.y(), -0.5 * p.bay_width, 1e-12);
    EXPECT_GT(brace.b.z() - brace.a.z(), 0.5 * p.lift_height);
  }
}

TEST(GenerateTruss, ScaffoldBayRejectsBadParameters) {
  GeneratorParams p;
  p.type = "scaffold_bay";
  p.lift_height = 2.0;  // brace √(2² + 2²) − linkers ≈ 2.69 m
  EXPECT_EQ(BadParam(p), "lift_height");
  p = GeneratorParams{};
  p.type = "scaffold_bay";
  p.bay_width = 0.85;  // 0.75 m transoms
  EXPECT_EQ(BadParam(p), "bay_width");
  p.bay_width = 2.5;
  EXPECT_EQ(BadParam(p), "bay_width");
  p = GeneratorParams{};
  p.type = "scaffold_bay";
  p.bay_length = 0.7;
  EXPECT_EQ(BadParam(p), "bay_length");
  p = GeneratorParams{};
  p.type = "scaffold_bay";
  p.lifts = 0;
  EXPECT_EQ(BadParam(p), "lifts");
}

// -------------------------------------------------------------- tower ----

TEST(GenerateTruss, TowerHasLegsBeamsAndABracedFaceEveryLift) {
  for (const char* bracing : {"none", "single", "alternating"}) {
    for (int lifts : {1, 4}) {
      SCOPED_TRACE(std::string(bracing) + " " + std::to_string(lifts));
      GeneratorParams p;
      p.type = "tower";
      p.bay_width = 1.2;
      p.lift_height = 1.4;
      p.lifts = lifts;
      p.bracing = bracing;
      const models::Truss truss = GenerateTruss(p);
      const bool braced = std::string(bracing) != "none";
      // per lift: 4 legs, 4 beams at its top, 4 diagonals when braced
      EXPECT_EQ(truss.members.size(), (braced ? 12u : 8u) * lifts);
      EXPECT_EQ(truss.linkers.size(), 4u * (lifts + 1));
      ExpectWellFormed(truss, p);
      const double h = p.linker_half_size;
      EXPECT_NEAR(truss.MemberById("leg3_0").Length(), 1.4 - 2 * h, 1e-12);
      EXPECT_NEAR(truss.MemberById("beam2_0").Length(), 1.2 - 2 * h, 1e-12);
      // the top beams are at the top of the last lift
      EXPECT_NEAR(truss.MemberById(fmt::format("beam0_{}", lifts - 1)).a.z(),
                  0.1 + h + lifts * 1.4, 1e-12);
      if (!braced) continue;
      // face 0 is y = −w/2, face 1 is x = +w/2: a diagonal lies in its face
      for (int lift = 0; lift < lifts; ++lift) {
        const models::Member& d0 =
            truss.MemberById(fmt::format("diag0_{}", lift));
        const models::Member& d1 =
            truss.MemberById(fmt::format("diag1_{}", lift));
        EXPECT_NEAR(d0.a.y(), -0.6, 1e-12);
        EXPECT_NEAR(d0.b.y(), -0.6, 1e-12);
        EXPECT_NEAR(d1.a.x(), 0.6, 1e-12);
        EXPECT_NEAR(d1.b.x(), 0.6, 1e-12);
        // a rises to b; single always toward +x in face 0, alternating
        // toward −x on every other lift
        EXPECT_GT(d0.b.z(), d0.a.z() + 1.0);
        const bool toward_plus_x =
            std::string(bracing) == "single" || lift % 2 == 0;
        EXPECT_EQ(d0.b.x() > d0.a.x(), toward_plus_x) << lift;
      }
    }
  }
}

TEST(GenerateTruss, TowerRejectsBadParameters) {
  GeneratorParams p;
  p.type = "tower";
  p.bracing = "x";
  EXPECT_EQ(BadParam(p), "bracing");
  p.bracing = "single";
  p.bay_width = 1.2;
  p.lift_height = 2.5;  // diagonals √(1.2² + 2.5²) − linkers ≈ 2.66 m
  EXPECT_EQ(BadParam(p), "lift_height");
  p.bracing = "none";  // without diagonals 2.4 m legs are fine
  EXPECT_NO_THROW(ValidateGeneratorParams(p));
  p.bay_width = 0.85;  // 0.75 m beams
  EXPECT_EQ(BadParam(p), "bay_width");
  p = GeneratorParams{};
  p.type = "tower";
  p.lifts = 0;
  EXPECT_EQ(BadParam(p), "lifts");
}

// ------------------------------------------------------------- girder ----

TEST(GenerateTruss, PrattGirderHasVerticalsAndDiagonalsFallingToMidspan) {
  GeneratorParams p;
  p.type = "girder";
  p.pattern = "pratt";
  p.span = 6.0;
  p.panels = 4;
  p.depth = 1.2;
  p.elevation = 1.5;
  const models::Truss truss = GenerateTruss(p);
  // 2 posts, 4 + 4 chord segments, 4 diagonals, 5 verticals
  EXPECT_EQ(truss.members.size(), 19u);
  EXPECT_EQ(truss.linkers.size(), 12u);  // 5 + 5 panel points, 2 feet
  ExpectWellFormed(truss, p);
  const double h = p.linker_half_size;
  EXPECT_NEAR(truss.MemberById("bottom1").Length(), 1.5 - 2 * h, 1e-12);
  EXPECT_NEAR(truss.MemberById("vertical2").Length(), 1.2 - 2 * h, 1e-12);
  EXPECT_NEAR(truss.MemberById("post1").Length(), 1.5 - 2 * h, 1e-12);
  // the posts stand on the feet at the ends of the span
  EXPECT_NEAR(truss.MemberById("post0").a.x(), -3.0, 1e-12);
  EXPECT_NEAR(truss.MemberById("post1").a.x(), 3.0, 1e-12);
  // left half: from the top down toward midspan; right half mirrored
  for (int i = 0; i < 4; ++i) {
    const models::Member& d = truss.MemberById(fmt::format("diag{}", i));
    const Eigen::Vector3d& upper = d.a.z() > d.b.z() ? d.a : d.b;
    const Eigen::Vector3d& lower = d.a.z() > d.b.z() ? d.b : d.a;
    EXPECT_GT(std::abs(lower.x()), 0.0);
    EXPECT_LT(std::abs(lower.x()), std::abs(upper.x())) << i;
    EXPECT_NEAR(d.a.y(), 0.0, 1e-12);
  }
}

TEST(GenerateTruss, WarrenGirderHasAlternatingDiagonalsOnly) {
  GeneratorParams p;
  p.type = "girder";
  p.pattern = "warren";
  p.span = 7.5;
  p.panels = 5;
  p.depth = 1.3;
  const models::Truss truss = GenerateTruss(p);
  // 2 posts, 5 bottom and 4 top chord segments, 10 diagonals
  EXPECT_EQ(truss.members.size(), 21u);
  EXPECT_EQ(truss.linkers.size(), 13u);  // 6 bottom, 5 top, 2 feet
  ExpectWellFormed(truss, p);
  EXPECT_EQ(truss.FindMember("vertical0"), std::nullopt);
  // diag 2i rises to the top point over panel i's middle, 2i + 1 falls
  const models::Member& up = truss.MemberById("diag2");
  const models::Member& down = truss.MemberById("diag3");
  EXPECT_GT(up.b.z(), up.a.z());
  EXPECT_LT(down.b.z(), down.a.z());
  EXPECT_NEAR(0.5 * (up.b.x() + down.a.x()), -3.75 + 1.5 * 1.5, 1e-9);
}

TEST(GenerateTruss, GirderRejectsBadParameters) {
  GeneratorParams p;
  p.type = "girder";
  p.pattern = "howe";
  EXPECT_EQ(BadParam(p), "pattern");
  p.pattern = "pratt";
  p.span = 3.0;  // 0.75 m panels: 0.65 m chords
  EXPECT_EQ(BadParam(p), "span");
  p.span = 6.0;
  p.depth = 2.4;  // diagonals √(1.5² + 2.4²) − linkers ≈ 2.73 m
  EXPECT_EQ(BadParam(p), "depth");
  p.pattern = "warren";  // √(0.75² + 2.4²) − linkers ≈ 2.4 m
  EXPECT_NO_THROW(ValidateGeneratorParams(p));
  p.elevation = 0.7;
  EXPECT_EQ(BadParam(p), "elevation");
  p.elevation = 1.5;
  p.panels = 0;
  EXPECT_EQ(BadParam(p), "panels");
}

TEST(GenerateTruss, DefaultParamsOfEveryTypeAreValid) {
  for (const char* type :
       {"random", "ladder", "scaffold_bay", "tower", "girder"}) {
    SCOPED_TRACE(type);
    GeneratorParams p;
    p.type = type;
    EXPECT_NO_THROW(ValidateGeneratorParams(p));
    ExpectWellFormed(GenerateTruss(p), p);
  }
}

}  // namespace
}  // namespace climb::scenarios
