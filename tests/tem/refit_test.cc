// Modelling from a close look: tem::RefitMemberWeighted (a member refitted
// to points of unequal noise) and tem::FindUnmodelledMembers.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>

#include "tem/modelling.h"
#include "tem/synthetic.h"

namespace climb::tem {
namespace {

const models::Member kTrue{"m0", {0, 0, 1}, {2, 0, 1}, 0.025};

// n points on kTrue's surface between s0 and s1 along it, on the arc of
// angles [t0, t1] around it (0 along +z, π/2 along −y), with Gaussian noise
// σ along the normal, moved by `bias`; each point reported with `sigma`
void AddSurface(int n, double s0, double s1, double t0, double t1, double noise,
                const Eigen::Vector3d& bias, float sigma, std::mt19937* rng,
                WeightedPoints* out) {
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> g(0, noise);
  for (int i = 0; i < n; ++i) {
    const double s = s0 + (s1 - s0) * u(*rng), t = t0 + (t1 - t0) * u(*rng);
    const Eigen::Vector3d normal(0, -std::sin(t), std::cos(t));
    const Eigen::Vector3d p =
        kTrue.PointAt(s) + (kTrue.radius + g(*rng)) * normal + bias;
    out->points.push_back(p.cast<float>());
    out->sigma.push_back(sigma);
  }
}

// the distance of the member's axis from kTrue's at x = 1 m
double OffsetAtOneMetre(const models::Member& m) {
  const Eigen::Vector3d v = m.Direction();
  const Eigen::Vector3d p = m.a + (1.0 - m.a.x()) / v.x() * v;
  return (p - kTrue.PointAt(1.0)).norm();
}

// A scan's points along the whole member (2 mm noise, seen from −y and
// above, the whole cloud 5 mm too high: mapping drift) and a hand camera's
// over 0.4 m around s = 1 m (0.2 mm noise, true), and a model 6 mm off
// with a radius 3 mm too large.
struct Scene {
  WeightedPoints points;
  models::Member model = kTrue;
  explicit Scene(float scan_sigma, float hand_sigma) {
    std::mt19937 rng(7);
    AddSurface(2000, 0, 2, -0.3, 2.0, 0.002, {0, 0, 0.005}, scan_sigma, &rng,
               &points);
    AddSurface(3000, 0.8, 1.2, -1.2, 1.2, 0.0002, {0, 0, 0}, hand_sigma, &rng,
               &points);
    model.a += Eigen::Vector3d(0, 0.004, 0.0045);
    model.b += Eigen::Vector3d(0, 0.004, 0.0045);
    model.radius = 0.028;
  }
};

TEST(RefitMemberWeighted, WeightsByNoiseFollowTheCloseLook) {
  const TemOptions options;  // 20 mm band, 2 iterations, 3° max tilt
  // weighted by the points' real noise (3 mm and 0.2 mm): the 3000 close
  // points, 225 times the weight each, hold the axis where they see it
  Scene weighted(0.003f, 0.0002f);
  const Eigen::Vector3d at = weighted.model.PointAt(1.0);
  const WeightedRefit w =
      RefitMemberWeighted(weighted.model, weighted.points, at, options);
  ASSERT_TRUE(w.accepted) << w.why;
  EXPECT_GT(w.points, 4000u);
  // the model started 6 mm off; the close look alone is good to ~0.1 mm,
  // the drifted scan drags it by 5 mm / 225 per unit of relative count
  EXPECT_LT(OffsetAtOneMetre(w.member), 0.0005);
  EXPECT_NEAR(w.member.radius, 0.025, 0.0005);
  EXPECT_NEAR(w.axis_shift, 0.006, 0.001);
  // the same points weighted alike: the drifted scan pulls the axis up
  Scene equal(0.001f, 0.001f);
  const WeightedRefit e =
      RefitMemberWeighted(equal.model, equal.points, at, options);
  ASSERT_TRUE(e.accepted) << e.why;
  EXPECT_GT(OffsetAtOneMetre(e.member), 3 * OffsetAtOneMetre(w.member));
  EXPECT_GT(OffsetAtOneMetre(e.member), 0.001);
}

TEST(RefitMemberWeighted, KeepsTheMemberWithoutEnoughSurface) {
  const TemOptions options;
  Scene scene(0.003f, 0.0002f);
  const Eigen::Vector3d at = scene.model.PointAt(1.0);
  // a model 120 mm away: no point within its surface's 20 mm band
  models::Member far = scene.model;
  far.a.y() += 0.12;
  far.b.y() += 0.12;
  const WeightedRefit r = RefitMemberWeighted(far, scene.points, at, options);
  EXPECT_FALSE(r.accepted);
  EXPECT_NE(r.why.find("points on its surface"), std::string::npos) << r.why;
  EXPECT_EQ(r.member.a, far.a);
  // one sigma short
  WeightedPoints bad = scene.points;
  bad.sigma.pop_back();
  EXPECT_THROW(RefitMemberWeighted(scene.model, bad, at, options),
               std::invalid_argument);
}

}  // namespace
}  // namespace climb::tem

namespace climb::tem {
namespace {

// A close view (0.5 mm noise, from above) of a pole m0 along x and of m1
// along y crossing 0.15 m above it, cut to 0.25 m around the crossing.
std::vector<Eigen::Vector3f> CrossingView(const models::Truss& truth) {
  SyntheticOptions o;
  o.noise = 0.0005;
  o.view = {0, 0, 1};
  o.ground = false;
  std::vector<Eigen::Vector3f> view;
  for (const Eigen::Vector3f& p : SampleTrussCloud(truth, o).points) {
    if ((p - Eigen::Vector3f(0.5f, 0.0f, 1.07f)).norm() < 0.25f)
      view.push_back(p);
  }
  return view;
}

TEST(FindUnmodelledMembers, AddsWhatTheViewShowsAndTheModelLacks) {
  models::Truss truth;
  truth.members.push_back({"m0", {0, 0, 1}, {1, 0, 1}, 0.025});
  truth.members.push_back({"p", {0.5, -0.6, 1.15}, {0.5, 0.6, 1.15}, 0.022});
  const std::vector<Eigen::Vector3f> view = CrossingView(truth);
  models::Truss model;
  model.members.push_back(truth.members[0]);
  const std::vector<models::Member> found = FindUnmodelledMembers(
      view, model, 0.01, InitialOptions::CloseView(), TemOptions{});
  ASSERT_EQ(found.size(), 1u);
  const models::Member& m = found[0];
  EXPECT_EQ(m.id, "m1");  // the model's first free id
  // 0.5 mm noise over a 0.5 m run: the axis within 2 mm, 1°, the radius
  // within 2 mm (the view sees the upper half)
  EXPECT_LT(models::DistanceToAxis(m.a, truth.members[1]), 0.002);
  EXPECT_LT(models::DistanceToAxis(m.b, truth.members[1]), 0.002);
  EXPECT_GT(std::abs(m.Direction().dot(truth.members[1].Direction())),
            std::cos(M_PI / 180));
  EXPECT_NEAR(m.radius, 0.022, 0.002);
  // the view's stretch of it: 2 × sqrt(0.25² − 0.08²) ≈ 0.47 m
  EXPECT_NEAR(m.Length(), 0.47, 0.05);
  // a model with both explains the whole view
  model.members.push_back(truth.members[1]);
  EXPECT_TRUE(FindUnmodelledMembers(view, model, 0.01,
                                    InitialOptions::CloseView(), TemOptions{})
                  .empty());
}

}  // namespace
}  // namespace climb::tem
