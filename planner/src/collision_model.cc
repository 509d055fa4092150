#include "collision_model.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace climb::planner {
namespace {

using Eigen::Vector3d;

// distance from segment a–b (in the box's frame) to the box of half extents
// h. Along the segment the squared distance is Σ_k max(|a_k + t d_k| − h_k,
// 0)², a convex piecewise quadratic whose pieces end where the segment
// crosses a face plane: minimised exactly piece by piece.
double SegmentBoxDistance(const Vector3d& a, const Vector3d& b,
                          const Vector3d& h) {
  const Vector3d d = b - a;
  double ts[8];
  int n = 0;
  ts[n++] = 0;
  ts[n++] = 1;
  for (int k = 0; k < 3; ++k) {
    if (std::abs(d[k]) < 1e-15) continue;
    for (const double face : {h[k], -h[k]}) {
      const double t = (face - a[k]) / d[k];
      if (t > 0 && t < 1) ts[n++] = t;
    }
  }
  for (int i = 1; i < n; ++i)  // insertion sort of at most 8
    for (int j = i; j > 0 && ts[j] < ts[j - 1]; --j)
      std::swap(ts[j], ts[j - 1]);
  double best = std::numeric_limits<double>::infinity();
  for (int i = 0; i + 1 < n; ++i) {
    // the quadratic A t² + B t + C of the faces outside at the piece's middle
    const double mid = 0.5 * (ts[i] + ts[i + 1]);
    double A = 0, B = 0, C = 0;
    for (int k = 0; k < 3; ++k) {
      const double x = a[k] + mid * d[k];
      if (std::abs(x) <= h[k]) continue;
      const double off = a[k] - (x > 0 ? h[k] : -h[k]);
      A += d[k] * d[k];
      B += 2 * off * d[k];
      C += off * off;
    }
    const double t = A > 0 ? std::clamp(-B / (2 * A), ts[i], ts[i + 1]) : ts[i];
    best = std::min(best, std::max(0.0, (A * t + B) * t + C));
  }
  return std::sqrt(best);
}

// separating-axis test of two boxes: the largest separation over the 15
// axes (faces of each, cross products of edges); ≤ 0 is the overlap depth
double BoxBoxGap(const PrimitiveModel::Shape& a,
                 const PrimitiveModel::Shape& b) {
  const Vector3d T = b.p0 - a.p0;
  double gap = -std::numeric_limits<double>::infinity();
  auto axis = [&](const Vector3d& L) {
    const double n = L.norm();
    if (n < 1e-9) return;  // parallel edges: a face axis covers it
    const Vector3d u = L / n;
    const double ra = (a.R.transpose() * u).cwiseAbs().dot(a.h);
    const double rb = (b.R.transpose() * u).cwiseAbs().dot(b.h);
    gap = std::max(gap, std::abs(T.dot(u)) - ra - rb);
  };
  for (int i = 0; i < 3; ++i) axis(a.R.col(i));
  for (int i = 0; i < 3; ++i) axis(b.R.col(i));
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) axis(a.R.col(i).cross(b.R.col(j)));
  return gap;
}

bool BoxesOverlap(const Vector3d& lo1, const Vector3d& hi1, const Vector3d& lo2,
                  const Vector3d& hi2) {
  return (lo1.array() <= hi2.array()).all() &&
         (lo2.array() <= hi1.array()).all();
}

Verdict Combine(Verdict a, Verdict b) {
  if (a == Verdict::kContact || b == Verdict::kContact)
    return Verdict::kContact;
  if (a == Verdict::kUnsure || b == Verdict::kUnsure) return Verdict::kUnsure;
  return Verdict::kFree;
}

// a cylinder's shapes: the capsule of its radius around its whole axis and
// its bounding box contain it; the capsule on its axis shortened by the
// radius at each end, and the box of its section's inscribed square along
// its length, lie inside it. R's z is the axis.
void CylinderShapes(const Vector3d& c, const Eigen::Matrix3d& R, double radius,
                    double half_length, PrimitiveModel::Bounds* b) {
  const Vector3d axis = R.col(2);
  b->cylinder = true;
  b->outer.p0 = c - half_length * axis;
  b->outer.p1 = c + half_length * axis;
  b->outer.r = radius;
  b->box.box = true;
  b->box.p0 = c;
  b->box.R = R;
  b->box.h = Vector3d(radius, radius, half_length);
  const double h = std::max(half_length - radius, 0.0);
  b->inner.p0 = c - h * axis;
  b->inner.p1 = c + h * axis;
  b->inner.r = std::min(radius, half_length);
  b->inner_box = b->box;
  b->inner_box.h =
      Vector3d(M_SQRT1_2 * radius, M_SQRT1_2 * radius, half_length);
}

}  // namespace

double PrimitiveModel::Gap(const Shape& a, const Shape& b) {
  // a box lies within |h| of its centre: shapes apart by that bound need no
  // exact test (the bound is then the gap reported)
  if (a.box && b.box) {
    const double bound = (a.p0 - b.p0).norm() - a.h.norm() - b.h.norm();
    return bound > kFreeGap ? bound : BoxBoxGap(a, b);
  }
  if (a.box || b.box) {
    const Shape& box = a.box ? a : b;
    const Shape& cap = a.box ? b : a;
    const double bound =
        models::SegmentDistance(cap.p0, cap.p1, box.p0, box.p0) - cap.r -
        box.h.norm();
    if (bound > kFreeGap) return bound;
    const Vector3d p0 = box.R.transpose() * (cap.p0 - box.p0);
    const Vector3d p1 = box.R.transpose() * (cap.p1 - box.p0);
    return SegmentBoxDistance(p0, p1, box.h) - cap.r;
  }
  return models::SegmentDistance(a.p0, a.p1, b.p0, b.p1) - a.r - b.r;
}

// free when any two shapes containing the geoms are apart (for a cylinder
// the capsule is tight along its sides, the box at its ends: a T link's end
// and the I body beyond the T3 housing overlap as capsules at every
// configuration); a contact when their inner shapes overlap
Verdict PrimitiveModel::PairVerdict(const Bounds& a, const Bounds& b) {
  if (Gap(a.outer, b.outer) > kFreeGap) return Verdict::kFree;
  if (a.cylinder || b.cylinder) {
    const Shape& box_a = a.cylinder ? a.box : a.outer;
    const Shape& box_b = b.cylinder ? b.box : b.outer;
    if (Gap(box_a, box_b) > kFreeGap) return Verdict::kFree;
    if (a.cylinder && b.cylinder &&
        (Gap(a.box, b.outer) > kFreeGap || Gap(a.outer, b.box) > kFreeGap)) {
      return Verdict::kFree;
    }
  }
  // the square inside a cylinder's section, full length, reaches its caps
  // where the inner capsule stops a radius short
  auto sure = [](const Shape& x, const Shape& y) {
    return Gap(x, y) <= -kSureDepth;
  };
  if (sure(a.inner, b.inner)) return Verdict::kContact;
  if (a.cylinder && (sure(a.inner_box, b.inner) ||
                     (b.cylinder && sure(a.inner_box, b.inner_box)))) {
    return Verdict::kContact;
  }
  if (b.cylinder && sure(a.inner, b.inner_box)) return Verdict::kContact;
  return Verdict::kUnsure;
}

PrimitiveModel::PrimitiveModel(
    const std::vector<sim::RobotGeomShape>& robot,
    const std::vector<std::pair<int, int>>& self_pairs,
    const models::Truss& truss)
    : self_pairs_(self_pairs), ground_(truss.ground_height) {
  for (const sim::RobotGeomShape& g : robot) {
    RobotPart part;
    part.body = g.body;
    part.gripper = g.gripper;
    part.X_BG = g.X_BG;
    if (g.type == sim::RobotGeomShape::Type::kCylinder) {
      part.radius = g.size.x();
      part.half_length = g.size.y();
    } else if (g.type == sim::RobotGeomShape::Type::kBox) {
      part.box = true;
      part.half = g.size;
    } else {
      throw std::invalid_argument(fmt::format(
          "PrimitiveModel: robot geom '{}' is neither a cylinder nor a box",
          g.name));
    }
    parts_.push_back(part);
  }
  for (int i = 0; i < static_cast<int>(truss.members.size()); ++i) {
    const models::Member& m = truss.members[i];
    TrussObject o;
    o.member = i;
    // any frame whose z is the axis
    const Eigen::Matrix3d R =
        Eigen::Quaterniond::FromTwoVectors(Vector3d::UnitZ(), m.Direction())
            .toRotationMatrix();
    CylinderShapes(0.5 * (m.a + m.b), R, m.radius, 0.5 * m.Length(), &o.bounds);
    objects_.push_back(o);
  }
  for (const models::Linker& l : truss.linkers) {
    TrussObject o;
    Shape& outer = o.bounds.outer;
    outer.p0 = outer.p1 = l.position;
    if (l.shape == models::LinkerShape::kSphere) {
      // the scene's sphere is an icosphere whose hull lies within 0.4% of
      // the radius inside the sphere (sim/scene.cc)
      outer.r = l.size.x();
      o.bounds.inner = outer;
      o.bounds.inner.r = 0.99 * l.size.x();
    } else {
      outer.box = true;
      outer.h = l.size;
      o.bounds.inner = outer;
    }
    objects_.push_back(o);
  }
  for (int k = 0; k < 3; ++k) {
    lo_[k].resize(objects_.size());
    hi_[k].resize(objects_.size());
  }
  for (size_t i = 0; i < objects_.size(); ++i) {
    const Shape& s = objects_[i].bounds.outer;
    const Vector3d ext = s.box ? s.h : Vector3d::Constant(s.r);
    const Vector3d lo = s.p0.cwiseMin(s.p1) - ext;
    const Vector3d hi = s.p0.cwiseMax(s.p1) + ext;
    for (int k = 0; k < 3; ++k) {
      lo_[k][i] = lo[k];
      hi_[k][i] = hi[k];
    }
  }
  placed_.resize(parts_.size());
  near_.reserve(objects_.size());
}

void PrimitiveModel::Place(const std::array<Eigen::Isometry3d, 7>& X_WB) {
  for (size_t i = 0; i < parts_.size(); ++i) {
    const RobotPart& part = parts_[i];
    Placed& p = placed_[i];
    const Eigen::Isometry3d& X = X_WB[part.body];
    const Vector3d c = X.linear() * part.X_BG.translation() + X.translation();
    Shape& outer = p.bounds.outer;
    if (part.box) {
      outer.box = true;
      outer.p0 = c;
      outer.R = X.linear() * part.X_BG.linear();
      outer.h = part.half;
      p.bounds.inner = outer;
      const Vector3d ext = outer.R.cwiseAbs() * part.half;
      p.lo = outer.p0 - ext;
      p.hi = outer.p0 + ext;
    } else {
      CylinderShapes(c, X.linear() * part.X_BG.linear(), part.radius,
                     part.half_length, &p.bounds);
      p.lo = outer.p0.cwiseMin(outer.p1).array() - part.radius;
      p.hi = outer.p0.cwiseMax(outer.p1).array() + part.radius;
    }
  }
}

// the ground plane against each part's exact lowest point
Verdict PrimitiveModel::Ground() const {
  Verdict v = Verdict::kFree;
  for (size_t i = 0; i < parts_.size(); ++i) {
    const Shape& s = placed_[i].bounds.outer;
    double lowest = 0;
    if (s.box) {
      lowest = s.p0.z() - s.R.row(2).cwiseAbs().dot(s.h);
    } else {
      const Vector3d c = 0.5 * (s.p0 + s.p1), half = 0.5 * (s.p1 - s.p0);
      const double hl = half.norm();
      const double az = hl > 0 ? half.z() / hl : 1.0;
      lowest = c.z() - std::abs(half.z()) -
               s.r * std::sqrt(std::max(0.0, 1.0 - az * az));
    }
    const double gap = lowest - ground_;
    if (gap <= -kSureDepth) return Verdict::kContact;
    if (gap <= kFreeGap) v = Verdict::kUnsure;
  }
  return v;
}

Verdict PrimitiveModel::Self() const {
  Verdict v = Verdict::kFree;
  for (const auto& [i, j] : self_pairs_) {
    const Placed& a = placed_[i];
    const Placed& b = placed_[j];
    if (!BoxesOverlap(a.lo, a.hi, b.lo, b.hi)) continue;
    v = Combine(v, PairVerdict(a.bounds, b.bounds));
    if (v == Verdict::kContact) return v;
  }
  return v;
}

Verdict PrimitiveModel::Truss(const AllowedContacts& allowed) {
  Vector3d lo = placed_.front().lo, hi = placed_.front().hi;
  for (const Placed& p : placed_) {
    lo = lo.cwiseMin(p.lo);
    hi = hi.cwiseMax(p.hi);
  }
  // the objects whose boxes meet the robot's: one pass over plain arrays
  near_.clear();
  const size_t n = objects_.size();
  for (size_t i = 0; i < n; ++i) {
    const bool overlap = (lo_[0][i] <= hi[0]) & (hi_[0][i] >= lo[0]) &
                         (lo_[1][i] <= hi[1]) & (hi_[1][i] >= lo[1]) &
                         (lo_[2][i] <= hi[2]) & (hi_[2][i] >= lo[2]);
    if (overlap) near_.push_back(static_cast<int>(i));
  }
  const int swing = 3 - allowed.base_gripper;
  Verdict v = Verdict::kFree;
  for (const int k : near_) {
    const TrussObject& o = objects_[k];
    const Vector3d olo(lo_[0][k], lo_[1][k], lo_[2][k]);
    const Vector3d ohi(hi_[0][k], hi_[1][k], hi_[2][k]);
    for (size_t i = 0; i < parts_.size(); ++i) {
      const int g = parts_[i].gripper;
      if (o.member >= 0 && g != 0 &&
          ((g == allowed.base_gripper && o.member == allowed.base_member) ||
           (g == swing && (o.member == allowed.swing_target ||
                           o.member == allowed.swing_from)))) {
        continue;
      }
      const Placed& p = placed_[i];
      if (!BoxesOverlap(p.lo, p.hi, olo, ohi)) continue;
      v = Combine(v, PairVerdict(p.bounds, o.bounds));
      if (v == Verdict::kContact) return v;
    }
  }
  return v;
}

Verdict PrimitiveModel::Classify(const std::array<Eigen::Isometry3d, 7>& X_WB,
                                 const AllowedContacts& allowed) {
  Place(X_WB);
  const Verdict ground = Ground();
  if (ground == Verdict::kContact) return ground;
  const Verdict self = Self();
  if (self == Verdict::kContact) return self;
  return Combine(Combine(ground, self), Truss(allowed));
}

}  // namespace climb::planner
