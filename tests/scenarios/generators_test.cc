#include "scenarios/generators.h"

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
  p.type = "tower";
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

TEST(GenerateTruss, DefaultParamsOfEveryTypeAreValid) {
  for (const char* type : {"random", "ladder", "scaffold_bay"}) {
    SCOPED_TRACE(type);
    GeneratorParams p;
    p.type = type;
    EXPECT_NO_THROW(ValidateGeneratorParams(p));
    ExpectWellFormed(GenerateTruss(p), p);
  }
}

}  // namespace
}  // namespace climb::scenarios
