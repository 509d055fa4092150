// The fit of a cylinder of known radius by its points' shape
// (tem/src/shape_fit.h): what initial modelling does with a member seen from
// one side.

#include "shape_fit.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace climb::tem::internal {
namespace {

constexpr double kRadius = 0.022;

// A beam along x (x in ±0.5, axis at y = 0.6, z = 1.0, radius 22 mm) seen
// over a 100° arc facing −y, every 3 mm along and across, with `noise` m
// of radial noise (seeded); and, when `linkers`, two faces of a 0.1 m
// linker box at each end (the ring a cluster's ends add to its section).
std::vector<Eigen::Vector3d> OneSidedBeam(double noise, bool linkers) {
  std::vector<Eigen::Vector3d> p;
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0.0, noise);
  const double step = 0.003, half_arc = 50 * M_PI / 180;
  for (double x = -0.5; x <= 0.5; x += step) {
    for (double t = -half_arc; t <= half_arc; t += step / kRadius) {
      const double rho = kRadius + n(rng);  // t = 0 faces −y
      p.emplace_back(x, 0.6 - rho * std::cos(t), 1.0 + rho * std::sin(t));
    }
  }
  if (linkers) {
    // the box's faces towards −y and +z, at 50 mm from the axis
    for (double end : {-0.55, 0.55}) {
      for (double a = -0.05; a <= 0.05; a += step) {
        for (double b = -0.05; b <= 0.05; b += step) {
          p.emplace_back(end + a, 0.55, 1.0 + b);
          p.emplace_back(end + a, 0.6 + b, 1.05);
        }
      }
    }
  }
  return p;
}

// the axis's distance from the true one (y = 0.6, z = 1.0) where x = 0
double AxisOffset(const ShapeFit& f) {
  const Eigen::Vector3d at =
      f.point - f.point.x() / f.direction.x() * f.direction;
  return std::hypot(at.y() - 0.6, at.z() - 1.0);
}

TEST(FitCylinderOfRadius, PlacesTheAxisOfAOneSidedArc) {
  // with the true radius the axis lies where the arc puts it: 2 mm noise
  // over ~300 points a slice leaves well under 1 mm; the principal
  // direction of a 1 m cloud 2 cm across is within 0.1°
  const std::vector<Eigen::Vector3d> p = OneSidedBeam(0.002, true);
  const std::optional<ShapeFit> f = FitCylinderOfRadius(p, kRadius, 0.01, 150);
  ASSERT_TRUE(f);
  EXPECT_LT(AxisOffset(*f), 0.001);
  EXPECT_GT(std::abs(f->direction.x()), std::cos(0.1 * M_PI / 180));
  // the arc's points are on its surface (a 1 cm band is 5 σ of the noise:
  // all but a handful, allowing for the fit's own error) and the linker
  // faces, 28 mm and more off the circle, are not
  // (the arc's points come first, the same without the linkers)
  const size_t arc_points = OneSidedBeam(0.002, false).size();
  size_t on_linkers = 0;
  for (size_t k : f->inliers) on_linkers += k >= arc_points ? 1 : 0;
  EXPECT_EQ(on_linkers, 0u);
  EXPECT_GE(f->inliers.size(), arc_points - 5);
  EXPECT_LE(f->inliers.size(), arc_points);
}

TEST(FitCylinderOfRadius, AWrongRadiusMovesTheAxisByItsError) {
  // the arc fixes its apex, not its radius: a radius 5 mm too large puts
  // the axis about 5 mm further behind the apex (within 1.5 mm: the circle
  // of the wrong radius also bends to the arc's flanks)
  const std::vector<Eigen::Vector3d> p = OneSidedBeam(0.002, false);
  const std::optional<ShapeFit> f =
      FitCylinderOfRadius(p, kRadius + 0.005, 0.01, 150);
  ASSERT_TRUE(f);
  const Eigen::Vector3d at =
      f->point - f->point.x() / f->direction.x() * f->direction;
  EXPECT_NEAR(at.y() - 0.6, 0.005, 0.0015);
  EXPECT_NEAR(at.z(), 1.0, 0.001);
}

TEST(FitCylinderOfRadius, RefusesWhatIsNoMember) {
  // a 0.2 m square patch is not elongated
  std::vector<Eigen::Vector3d> patch;
  for (double a = 0; a < 0.2; a += 0.005)
    for (double b = 0; b < 0.2; b += 0.005) patch.emplace_back(a, b, 0);
  EXPECT_FALSE(FitCylinderOfRadius(patch, kRadius, 0.01, 150));
  // the beam, asked for more inliers than it has
  const std::vector<Eigen::Vector3d> p = OneSidedBeam(0.002, false);
  EXPECT_FALSE(FitCylinderOfRadius(p, kRadius, 0.01, p.size() + 1));
}

}  // namespace
}  // namespace climb::tem::internal
