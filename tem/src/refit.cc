// Modelling from a close look. The weighted least-squares refit of one
// member (RefitMemberWeighted): the cylinder's residuals are written here,
// the optimisation is Eigen's Levenberg–Marquardt (PCL's cylinder optimiser
// takes no weights). And the members a view shows that the model lacks
// (FindUnmodelledMembers): the initial modelling of what the model does not
// explain.

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <unsupported/Eigen/LevenbergMarquardt>
#include <unsupported/Eigen/NumericalDiff>

#include "tem/modelling.h"

namespace climb::tem {
namespace {

// The parameters x = (dx, dy, tx, ty, r) of a cylinder near member frame M:
// the axis through X_WM · (dx, dy, 0) along R_WM · (tx, ty, 1) normalised,
// radius r. The member's own axis is x = (0, 0, 0, 0, radius).
struct Cylinder {
  Eigen::Vector3d p0, v;
  double r;
};

Cylinder Decode(const Eigen::Isometry3d& X_WM, const Eigen::VectorXd& x) {
  return {X_WM * Eigen::Vector3d(x[0], x[1], 0.0),
          (X_WM.linear() * Eigen::Vector3d(x[2], x[3], 1.0)).normalized(),
          x[4]};
}

// residual i: sqrt(w_i) · (distance of point i to the axis − r)
struct Residuals : Eigen::DenseFunctor<double> {
  Residuals(const Eigen::Isometry3d& X_WM,
            const std::vector<Eigen::Vector3d>& p,
            const std::vector<double>& sqrt_w)
      : Eigen::DenseFunctor<double>(5, static_cast<int>(p.size())),
        X_WM_(X_WM),
        p_(p),
        sqrt_w_(sqrt_w) {}

  int operator()(const InputType& x, ValueType& f) const {
    const Cylinder c = Decode(X_WM_, x);
    for (size_t i = 0; i < p_.size(); ++i) {
      const double d = (p_[i] - c.p0).cross(c.v).norm();
      f[static_cast<Eigen::Index>(i)] = sqrt_w_[i] * (d - c.r);
    }
    return 0;
  }

  const Eigen::Isometry3d& X_WM_;
  const std::vector<Eigen::Vector3d>& p_;
  const std::vector<double>& sqrt_w_;
};

// the points within `band` of m's surface along its length, with their
// weights' square roots 1/σ
void SurfacePoints(const models::Member& m, const WeightedPoints& in,
                   double band, std::vector<Eigen::Vector3d>* p,
                   std::vector<double>* sqrt_w) {
  p->clear();
  sqrt_w->clear();
  const Eigen::Isometry3d X_MW = MemberFrame(m).inverse();
  const double length = m.Length();
  for (size_t i = 0; i < in.points.size(); ++i) {
    const Eigen::Vector3d q = in.points[i].cast<double>();
    const Eigen::Vector3d q_M = X_MW * q;
    if (!(q_M.z() >= 0 && q_M.z() <= length)) continue;
    if (std::abs(q_M.head<2>().norm() - m.radius) > band) continue;
    p->push_back(q);
    sqrt_w->push_back(1.0 / std::max(static_cast<double>(in.sigma[i]), 1e-6));
  }
}

// one fit with this band: `fit` moves onto the optimised cylinder; false
// with *why when there are too few points or the solver fails
bool FitOnce(const WeightedPoints& in, double band, models::Member* fit,
             size_t* used, std::string* why) {
  std::vector<Eigen::Vector3d> p;
  std::vector<double> sqrt_w;
  SurfacePoints(*fit, in, band, &p, &sqrt_w);
  *used = p.size();
  if (p.size() < 20) {
    *why = "only " + std::to_string(p.size()) + " points on its surface";
    return false;
  }
  const Eigen::Isometry3d X_WM = MemberFrame(*fit);
  Residuals f(X_WM, p, sqrt_w);
  Eigen::NumericalDiff<Residuals> numeric(f);
  Eigen::LevenbergMarquardt<Eigen::NumericalDiff<Residuals>> lm(numeric);
  Eigen::VectorXd x(5);
  x << 0, 0, 0, 0, fit->radius;
  lm.minimize(x);
  if (!x.allFinite() || !(x[4] > 0)) {
    *why = "the solver did not converge";
    return false;
  }
  const Cylinder c = Decode(X_WM, x);
  Eigen::Vector3d v = c.v;
  if (v.dot(fit->Direction()) < 0) v = -v;
  models::Member next = *fit;
  next.a = c.p0 + (fit->a - c.p0).dot(v) * v;
  next.b = c.p0 + (fit->b - c.p0).dot(v) * v;
  next.radius = c.r;
  *fit = next;
  return true;
}

}  // namespace

WeightedRefit RefitMemberWeighted(const models::Member& member,
                                  const WeightedPoints& points,
                                  const Eigen::Vector3d& at,
                                  const TemOptions& options) {
  if (points.sigma.size() != points.points.size()) {
    throw std::invalid_argument(
        "RefitMemberWeighted: " + std::to_string(points.sigma.size()) +
        " sigmas for " + std::to_string(points.points.size()) + " points");
  }
  WeightedRefit out;
  out.member = member;
  models::Member fit = member;
  double band = options.refit_band;
  const int iterations = std::max(options.refit_iterations, 1);
  for (int it = 0; it < iterations; ++it, band /= 2) {
    if (!FitOnce(points, band, &fit, &out.points, &out.why)) return out;
  }
  const Eigen::Vector3d v = fit.Direction();
  const Eigen::Vector3d rel = at - fit.a;
  out.axis_shift = (rel - rel.dot(v) * v).norm();
  out.tilt = std::acos(std::min(1.0, std::abs(v.dot(member.Direction()))));
  if (out.tilt > options.refit_max_tilt) {
    out.why = "the refit tilts the axis by " +
              std::to_string(out.tilt * 180 / M_PI) + " degrees";
    return out;
  }
  if (out.axis_shift > options.refit_band) {
    out.why = "the refit moves the axis by " +
              std::to_string(out.axis_shift * 1e3) + " mm";
    return out;
  }
  out.accepted = true;
  out.member = fit;
  return out;
}

std::vector<models::Member> FindUnmodelledMembers(
    const std::vector<Eigen::Vector3f>& view, const models::Truss& model,
    double margin, const InitialOptions& options, const TemOptions& tem) {
  PointCloud rest;
  for (const Eigen::Vector3f& pf : view) {
    const Eigen::Vector3d p = pf.cast<double>();
    bool explained = false;
    for (const models::Member& m : model.members)
      explained =
          explained || models::DistanceToAxis(p, m) <= m.radius + margin;
    for (const models::Linker& l : model.linkers)
      explained = explained || l.Contains(p, margin);
    if (!explained) rest.points.push_back(pf);
  }
  std::vector<models::Member> found;
  if (static_cast<int>(rest.size()) < options.min_cylinder_points) return found;
  const InitialResult initial = ModelInitial(rest, options);
  std::vector<models::Member> all = model.members;
  for (models::Member m : initial.members) {
    const bool known = std::any_of(
        all.begin(), all.end(),
        [&](const models::Member& k) { return PiecesOfOneMember(m, k, tem); });
    if (known) continue;
    m.id = FreeMemberId(all);
    all.push_back(m);
    found.push_back(m);
  }
  return found;
}

}  // namespace climb::tem
