// A cylinder of known radius fitted to a member's points by their shape
// (shape_fit.h): principal axis, then a circle of that radius across it.

#include "shape_fit.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>

namespace climb::tem::internal {
namespace {

// A cluster seen along its principal direction: the mean, the axis (the
// principal direction) and the points' coordinates across it, in the frame
// (e1, e2) perpendicular to the axis.
struct Section {
  Eigen::Vector3d mean, axis, e1, e2;
  std::vector<Eigen::Vector2d> q;
};

// The section of `p`, or none when the points are not elongated (their
// spread along the principal direction less than 3 times that across).
// Only points in the middle 70% of the extent along the axis are in q: a
// cluster's ends hold the linkers, whose faces ring the member's section.
std::optional<Section> CrossSection(const std::vector<Eigen::Vector3d>& p) {
  Section s;
  s.mean = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& x : p) s.mean += x;
  s.mean /= double(p.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3d& x : p)
    cov += (x - s.mean) * (x - s.mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> pca(cov);
  if (pca.eigenvalues()(2) < 9 * pca.eigenvalues()(1)) return std::nullopt;
  s.axis = pca.eigenvectors().col(2);
  s.e1 = pca.eigenvectors().col(1);
  s.e2 = pca.eigenvectors().col(0);
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const Eigen::Vector3d& x : p) {
    lo = std::min(lo, (x - s.mean).dot(s.axis));
    hi = std::max(hi, (x - s.mean).dot(s.axis));
  }
  const double trim = 0.15 * (hi - lo);
  for (const Eigen::Vector3d& x : p) {
    const double along = (x - s.mean).dot(s.axis);
    if (along < lo + trim || along > hi - trim) continue;
    s.q.emplace_back((x - s.mean).dot(s.e1), (x - s.mean).dot(s.e2));
  }
  if (s.q.size() < 3) return std::nullopt;
  return s;
}

// Points q within `band` of the circle (c, r).
size_t OnCircle(const std::vector<Eigen::Vector2d>& q, const Eigen::Vector2d& c,
                double r, double band) {
  return std::count_if(q.begin(), q.end(), [&](const Eigen::Vector2d& x) {
    return std::abs((x - c).norm() - r) <= band;
  });
}

// The centre c of the circle of radius r nearest the points q from a start
// c (least squares of |q − c| − r, Gauss–Newton); none when it does not
// settle.
std::optional<Eigen::Vector2d> SettleCircle(
    const std::vector<Eigen::Vector2d>& q, double r, Eigen::Vector2d c) {
  for (int iteration = 0; iteration < 50; ++iteration) {
    Eigen::Matrix2d JtJ = Eigen::Matrix2d::Zero();
    Eigen::Vector2d Jtf = Eigen::Vector2d::Zero();
    for (const Eigen::Vector2d& x : q) {
      const Eigen::Vector2d d = x - c;
      const double n = d.norm();
      if (n < 1e-12) continue;
      const Eigen::Vector2d J = -d / n;  // d(|x − c| − r)/dc
      JtJ += J * J.transpose();
      Jtf += J * (n - r);
    }
    const Eigen::Vector2d step = JtJ.ldlt().solve(-Jtf);
    if (!step.allFinite()) return std::nullopt;
    c += step;
    if (step.norm() < 1e-7) return c;
  }
  return std::nullopt;
}

// The circle of radius r through an arc of points q: its centre lies off
// the arc's chord (q's principal direction) on one side or the other, so
// it is settled from both starts, r from the centroid across the chord,
// and the one with more points within `band` is taken.
std::optional<Eigen::Vector2d> CircleOfRadius(
    const std::vector<Eigen::Vector2d>& q, double r, double band) {
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  for (const Eigen::Vector2d& x : q) centroid += x;
  centroid /= double(q.size());
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  for (const Eigen::Vector2d& x : q)
    cov += (x - centroid) * (x - centroid).transpose();
  const Eigen::Vector2d across =
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(cov).eigenvectors().col(0);
  std::optional<Eigen::Vector2d> best;
  size_t best_count = 0;
  for (double side : {1.0, -1.0}) {
    const std::optional<Eigen::Vector2d> c =
        SettleCircle(q, r, centroid + side * r * across);
    if (!c) continue;
    const size_t count = OnCircle(q, *c, r, band);
    if (count > best_count) {
      best = c;
      best_count = count;
    }
  }
  return best;
}

}  // namespace

std::optional<ShapeFit> FitCylinderOfRadius(
    const std::vector<Eigen::Vector3d>& p, double radius, double band,
    size_t min_inliers) {
  // the fit, then again on its inliers alone: points of other members in
  // the set tilt the principal direction
  std::vector<size_t> members(p.size());
  for (size_t k = 0; k < p.size(); ++k) members[k] = k;
  for (int round = 0; round < 3; ++round) {
    std::vector<Eigen::Vector3d> subset;
    for (size_t k : members) subset.push_back(p[k]);
    const std::optional<Section> section = CrossSection(subset);
    if (!section) return std::nullopt;
    const std::optional<Eigen::Vector2d> centre =
        CircleOfRadius(section->q, radius, band);
    if (!centre) return std::nullopt;
    std::vector<size_t> on_surface;
    for (size_t k = 0; k < subset.size(); ++k) {
      const Eigen::Vector3d d = subset[k] - section->mean;
      const Eigen::Vector2d across(d.dot(section->e1), d.dot(section->e2));
      if (std::abs((across - *centre).norm() - radius) <= band)
        on_surface.push_back(members[k]);
    }
    if (on_surface.size() < min_inliers) return std::nullopt;
    const bool settled = on_surface.size() == members.size();
    members = std::move(on_surface);
    if (settled || round == 2) {
      return ShapeFit{section->mean + (*centre)(0) * section->e1 +
                          (*centre)(1) * section->e2,
                      section->axis, members};
    }
  }
  return std::nullopt;
}

}  // namespace climb::tem::internal
