// The gap rule of TEM (Eq. 3-4) and the merging of member pieces; plain
// Eigen, no PCL.
#include <algorithm>
#include <cmath>
#include <limits>

#include "tem/modelling.h"

namespace climb::tem {
namespace {

// distance of p from the infinite line through m's axis
double LineDistance(const Eigen::Vector3d& p, const models::Member& m) {
  const Eigen::Vector3d u = m.Direction();
  const Eigen::Vector3d d = p - m.a;
  return (d - d.dot(u) * u).norm();
}

// one member over the union of p and q on their length-weighted mean axis
models::Member Union(const models::Member& p, const models::Member& q) {
  const double lp = p.Length(), lq = q.Length();
  Eigen::Vector3d uq = q.Direction();
  if (uq.dot(p.Direction()) < 0) uq = -uq;
  const Eigen::Vector3d u = (lp * p.Direction() + lq * uq).normalized();
  const Eigen::Vector3d c =
      (lp * 0.5 * (p.a + p.b) + lq * 0.5 * (q.a + q.b)) / (lp + lq);
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const Eigen::Vector3d& e : {p.a, p.b, q.a, q.b}) {
    const double s = (e - c).dot(u);
    lo = std::min(lo, s);
    hi = std::max(hi, s);
  }
  models::Member m;
  m.id = p.id;
  m.a = c + lo * u;
  m.b = c + hi * u;
  m.radius = (lp * p.radius + lq * q.radius) / (lp + lq);
  return m;
}

}  // namespace

bool AxesCoincide(const models::Member& p, const models::Member& q,
                  double distance) {
  return std::max({LineDistance(q.a, p), LineDistance(q.b, p),
                   LineDistance(p.a, q), LineDistance(p.b, q)}) <= distance;
}

// A short piece's direction is the least certain (2° over a 0.7 m piece
// puts a 1.7 m member's far end 40 mm off its line), so a piece whose own
// two ends lie on the longer member's line merges too. The span gap keeps
// collinear members on either side of a linker apart.
bool PiecesOfOneMember(const models::Member& p_in, const models::Member& q_in,
                       const TemOptions& options) {
  const bool q_shorter = q_in.Length() <= p_in.Length();
  const models::Member& p = q_shorter ? p_in : q_in;  // the longer
  const models::Member& q = q_shorter ? q_in : p_in;
  const bool on_line = LineDistance(q.a, p) <= options.merge_distance &&
                       LineDistance(q.b, p) <= options.merge_distance;
  if (!on_line && !AxesCoincide(p, q, options.merge_distance)) return false;
  const Eigen::Vector3d u = p.Direction();
  const double s1 = (q.a - p.a).dot(u), s2 = (q.b - p.a).dot(u);
  const double lo = std::min(s1, s2), hi = std::max(s1, s2);
  const double gap = std::max({0.0, lo - p.Length(), -hi});
  return gap <= options.merge_gap;
}

GapEndpoint FindGapEndpoint(std::vector<double> projections, double epsilon,
                            double min_gap, double box_length, bool repeat) {
  GapEndpoint out;
  if (projections.empty()) return out;
  // Eq. 3: D_j sorted by distance from e; D_0 = 0 is e itself (step 7:
  // the current end is "marked as e", so the first gap is e → D_1)
  std::sort(projections.begin(), projections.end());
  for (double& d : projections) d = std::max(0.0, d);
  // gaps G_j = D_j − D_{j−1} over the first n projections
  const auto gaps = [&](size_t n, double* g_max, double* g_min) {
    *g_max = 0.0;
    *g_min = std::numeric_limits<double>::infinity();
    double previous = 0.0;
    for (size_t j = 0; j < n; ++j) {
      const double g = projections[j] - previous;
      *g_max = std::max(*g_max, g);
      if (g > 0) *g_min = std::min(*g_min, g);
      previous = projections[j];
    }
  };
  size_t n = projections.size();
  gaps(n, &out.g_max, &out.g_min);
  if (!std::isfinite(out.g_min)) {
    // all projections at e (G_min would be 0): nothing to extend
    out.g_min = 0.0;
    return out;
  }
  // Eq. 4 with the gaps normalised by G_min (the smallest non-zero gap):
  // the end is the first gap with G_j/G_min ≥ (G_max/G_min)·ε, i.e. G_j ≥
  // ε·G_max, and G_j ≥ min_gap. A far object in the box makes G_max the
  // gap before it; the stretch before that gap may still end in a sparse
  // trail (other members' points where they meet at a linker), so the rule
  // is applied again to the projections before the end found, with their
  // own G_max, until no gap qualifies
  bool cut = false;
  for (bool again = true; again;) {
    again = false;
    double g_max = 0, g_min = 0;
    gaps(n, &g_max, &g_min);
    if (!std::isfinite(g_min)) break;
    const double threshold = (g_max / g_min) * epsilon;
    double previous = 0.0;
    for (size_t j = 0; j < n; ++j) {
      const double g = projections[j] - previous;
      if (g >= min_gap && g / g_min >= threshold) {
        n = j;  // the end is D_{j−1}
        cut = true;
        again = repeat;
        break;
      }
      previous = projections[j];
    }
  }
  out.distance = n == 0 ? 0.0 : projections[n - 1];
  out.reached_box_end = !cut && box_length - out.distance < min_gap;
  return out;
}

std::vector<double> KeepDense(std::vector<double> d, double bin,
                              double min_count) {
  std::sort(d.begin(), d.end());
  std::vector<double> out;
  out.reserve(d.size());
  for (size_t i = 0; i < d.size();) {
    const double k = std::floor(d[i] / bin);
    size_t j = i;
    while (j < d.size() && std::floor(d[j] / bin) == k) ++j;
    if (static_cast<double>(j - i) >= min_count) {
      out.insert(out.end(), d.begin() + static_cast<std::ptrdiff_t>(i),
                 d.begin() + static_cast<std::ptrdiff_t>(j));
    }
    i = j;
  }
  return out;
}

std::vector<models::Member> MergeMembers(
    const std::vector<models::Member>& members, const TemOptions& options,
    std::vector<std::vector<size_t>>* merged_from) {
  std::vector<models::Member> out = members;
  std::vector<std::vector<size_t>> from(members.size());
  for (size_t i = 0; i < members.size(); ++i) from[i] = {i};
  // merge the first mergeable pair until none is left: a fixed point, so a
  // second call changes nothing
  for (bool changed = true; changed;) {
    changed = false;
    for (size_t i = 0; i < out.size() && !changed; ++i) {
      for (size_t j = i + 1; j < out.size() && !changed; ++j) {
        if (!PiecesOfOneMember(out[i], out[j], options)) continue;
        out[i] = Union(out[i], out[j]);
        from[i].insert(from[i].end(), from[j].begin(), from[j].end());
        out.erase(out.begin() + static_cast<std::ptrdiff_t>(j));
        from.erase(from.begin() + static_cast<std::ptrdiff_t>(j));
        changed = true;
      }
    }
  }
  for (auto& f : from) std::sort(f.begin(), f.end());
  if (merged_from) *merged_from = std::move(from);
  return out;
}

Eigen::Isometry3d MemberFrame(const models::Member& member) {
  const Eigen::Vector3d z = member.Direction();
  const Eigen::Vector3d x = models::ReferencePerpendicular(z);
  Eigen::Isometry3d X_WM = Eigen::Isometry3d::Identity();
  X_WM.linear().col(0) = x;
  X_WM.linear().col(1) = z.cross(x);
  X_WM.linear().col(2) = z;
  X_WM.translation() = member.a;
  return X_WM;
}

}  // namespace climb::tem
