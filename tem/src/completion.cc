// TEM (section III, Algorithm 1): sliding bounding boxes along each initial
// member, endpoints from the gaps between projected points, merging.
#include <fmt/format.h>
#include <pcl/filters/crop_box.h>
#include <pcl/sample_consensus/sac_model_cylinder.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "pcl_conversions.h"
#include "tem/modelling.h"

namespace climb::tem {
namespace {

using Clock = std::chrono::steady_clock;
using PclCloud = pcl::PointCloud<pcl::PointXYZ>;

double Seconds(Clock::time_point since) {
  return std::chrono::duration<double>(Clock::now() - since).count();
}

std::vector<int> Crop(const PclCloud::ConstPtr& cloud,
                      const Eigen::Isometry3d& X_WB, const Eigen::Vector3d& min,
                      const Eigen::Vector3d& max) {
  pcl::CropBox<pcl::PointXYZ> crop;
  crop.setInputCloud(cloud);
  crop.setMin(Eigen::Vector4f(min.x(), min.y(), min.z(), 1.0f));
  crop.setMax(Eigen::Vector4f(max.x(), max.y(), max.z(), 1.0f));
  // CropBox transforms the points, not the box (platform-notes): X_BW
  crop.setTransform(Eigen::Affine3f(X_WB.inverse().matrix().cast<float>()));
  pcl::Indices indices;
  crop.filter(indices);
  return std::vector<int>(indices.begin(), indices.end());
}

// the cross-section of Θ in the member frame M: the extent of the member's
// points across the axis, grown by the margin (±radius without points)
struct Section {
  double x0, x1, y0, y1;
};

Section CrossSection(const PclCloud& cloud, const std::vector<int>& points,
                     const Eigen::Isometry3d& X_MW, double radius,
                     double margin) {
  Section s{-radius, radius, -radius, radius};
  if (!points.empty()) {
    s = {std::numeric_limits<double>::infinity(),
         -std::numeric_limits<double>::infinity(),
         std::numeric_limits<double>::infinity(),
         -std::numeric_limits<double>::infinity()};
    for (int i : points) {
      const Eigen::Vector3d p_M =
          X_MW * cloud.points[i].getVector3fMap().cast<double>();
      s.x0 = std::min(s.x0, p_M.x());
      s.x1 = std::max(s.x1, p_M.x());
      s.y0 = std::min(s.y0, p_M.y());
      s.y1 = std::max(s.y1, p_M.y());
    }
  }
  return {s.x0 - margin, s.x1 + margin, s.y0 - margin, s.y1 + margin};
}

// the median count of the non-empty bins [k·bin, (k+1)·bin) of d
double MedianBinCount(std::vector<double> d, double bin) {
  if (d.empty()) return 0.0;
  std::sort(d.begin(), d.end());
  std::vector<double> counts;
  for (size_t i = 0; i < d.size();) {
    const double k = std::floor(d[i] / bin);
    size_t j = i;
    while (j < d.size() && std::floor(d[j] / bin) == k) ++j;
    counts.push_back(double(j - i));
    i = j;
  }
  std::nth_element(counts.begin(), counts.begin() + counts.size() / 2,
                   counts.end());
  return counts[counts.size() / 2];
}

// which initial member owns each of `n` points (−1: none); a point listed
// by several members is the last one's
std::vector<int> PointOwners(const std::vector<std::vector<int>>& member_points,
                             size_t n) {
  std::vector<int> owner(n, -1);
  for (size_t i = 0; i < member_points.size(); ++i) {
    for (int j : member_points[i]) {
      if (j >= 0 && static_cast<size_t>(j) < owner.size()) owner[j] = int(i);
    }
  }
  return owner;
}

// One initial member as its slid boxes see it: its frame M (origin at a, z
// along a → b), the box cross-section Θ, how far each box reaches past the
// current end, its own points per density bin, and which initial members'
// points may continue it (itself and the pieces on its axis).
struct SlidMember {
  const models::Member* member{nullptr};
  Eigen::Isometry3d X_WM{Eigen::Isometry3d::Identity()};
  Section section{};
  double reach{0};
  double own_per_bin{0};
  std::vector<bool> same;
};

// What the sliding boxes and the refit both read: the cloud without
// planes, its normals, which member owns each point, and the options.
class SurfaceReader {
 public:
  SurfaceReader(const PclCloud::ConstPtr& cloud,
                const std::vector<Eigen::Vector3f>& normals,
                const std::vector<int>& owner, const TemOptions& options)
      : cloud_(cloud),
        normals_(normals),
        owner_(owner),
        options_(options),
        min_radial_(std::cos(options.normal_tolerance)) {}

 protected:
  const PclCloud::ConstPtr cloud_;
  const std::vector<Eigen::Vector3f>& normals_;
  const std::vector<int>& owner_;
  const TemOptions& options_;
  const double min_radial_;
};

// Sliding boxes (Algorithm 1, steps 2-7) over the cloud without planes. A
// class, because every box reads the same cloud, normals, point owners and
// options.
class Slider : SurfaceReader {
 public:
  using SurfaceReader::SurfaceReader;

  // initial[i] with both ends slid as far as its surface goes on; `info`
  // says how far. A member of zero length is returned as it is
  models::Member Complete(const std::vector<models::Member>& initial,
                          const std::vector<int>& points, size_t i,
                          CompletionInfo* info) const {
    const models::Member& m = initial[i];
    info->initial_id = m.id;
    const double length = m.Length();
    if (!(length > 0)) return m;
    SlidMember sm;
    sm.member = &m;
    sm.X_WM = MemberFrame(m);
    sm.section = CrossSection(*cloud_, points, sm.X_WM.inverse(), m.radius,
                              options_.box_margin);
    // Eq. 2, m = λb − a and n = λa − b, read in the member's frame with its
    // origin at the midpoint of a and b (the only reading that does not
    // depend on where W's origin is): m − c = (λ + 1)(b − c), so each slid
    // box reaches λ·L/2 past the current end, and n mirrors it past a
    sm.reach = options_.lambda * length / 2.0;
    sm.own_per_bin =
        static_cast<double>(points.size()) / length * options_.density_bin;
    sm.same.assign(initial.size(), false);
    for (size_t k = 0; k < initial.size(); ++k) {
      sm.same[k] =
          k == i || AxesCoincide(m, initial[k], options_.merge_distance);
    }
    const double s_b =
        Slide(sm, length, +1.0, &info->slides_b, &info->points_collected);
    const double s_a =
        Slide(sm, 0.0, -1.0, &info->slides_a, &info->points_collected);
    info->extended_a = -s_a;
    info->extended_b = s_b - length;
    models::Member out = m;
    out.a = m.a + s_a * m.Direction();
    out.b = m.a + s_b * m.Direction();
    return out;
  }

  // The held member's seed (AddHeldMember) slid out at both ends, each end
  // first moved across the robot's shadow: to the nearest dense surface
  // points within `hidden` of it. No initial member owns a point here, and
  // the boxes reach `reach` past the end. Returns the new ends' s along the
  // seed's a → b in `s_a` and `s_b`
  void SlideHeld(const models::Member& seed, double hidden, double reach,
                 double* s_a, double* s_b) const {
    SlidMember sm;
    sm.member = &seed;
    sm.X_WM = MemberFrame(seed);
    sm.section = CrossSection(*cloud_, {}, sm.X_WM.inverse(), seed.radius,
                              options_.box_margin);
    sm.reach = reach;
    int slides = 0;
    size_t collected = 0;
    *s_b = Slide(sm, Unhide(sm, seed.Length(), +1.0, hidden), +1.0, &slides,
                 &collected);
    *s_a = Slide(sm, Unhide(sm, 0.0, -1.0, hidden), -1.0, &slides, &collected);
  }

 private:
  // the end s moved (sign +1 past b, −1 past a) to the first dense surface
  // points within `hidden` of it; s when there are none
  double Unhide(const SlidMember& sm, double s, double sign,
                double hidden) const {
    const double z0 = sign > 0 ? s : s - hidden;
    const double z1 = sign > 0 ? s + hidden : s;
    const std::vector<int> box =
        Crop(cloud_, sm.X_WM, {sm.section.x0, sm.section.y0, z0},
             {sm.section.x1, sm.section.y1, z1});
    std::vector<double> d = SurfaceProjections(sm, box, s, sign);
    const double per_bin = MedianBinCount(d, options_.density_bin);
    d = KeepDense(std::move(d), options_.density_bin,
                  options_.min_density * per_bin);
    return d.empty() ? s : s + sign * d.front();
  }

  // One end: `sign` +1 slides past b (s = L), −1 past a (s = 0); s is the
  // current end along M's z, D = sign·(z − s) ≥ 0 (Eq. 3). Returns the new
  // end's s; counts the boxes in `slides` and their points up to the new
  // end in `collected`
  double Slide(const SlidMember& sm, double s, double sign, int* slides,
               size_t* collected) const {
    for (int k = 0; k < options_.max_slides; ++k) {
      const double z0 = sign > 0 ? s : s - sm.reach;
      const double z1 = sign > 0 ? s + sm.reach : s;
      const std::vector<int> box =
          Crop(cloud_, sm.X_WM, {sm.section.x0, sm.section.y0, z0},
               {sm.section.x1, sm.section.y1, z1});
      std::vector<double> d = SurfaceProjections(sm, box, s, sign);
      // sparse bins are stray points: below min_density × the member's
      // own density (from its initial points, or from this box's median
      // bin when that is higher: the initial run of a member seen at a
      // grazing angle is sparser than its continuation)
      // (the median is taken before d moves into KeepDense)
      const double box_per_bin = MedianBinCount(d, options_.density_bin);
      d = KeepDense(
          std::move(d), options_.density_bin,
          options_.min_density * std::max(sm.own_per_bin, box_per_bin));
      const GapEndpoint end =
          FindGapEndpoint(d, options_.epsilon, options_.min_gap, sm.reach,
                          options_.repeat_gap_rule);
      ++*slides;
      for (double dj : d) *collected += dj <= end.distance ? 1 : 0;
      // step 7: the new end is marked as e and the next box starts there
      s += sign * end.distance;
      if (!end.reached_box_end) break;
    }
    return s;
  }

  // D_j of the box's points on the member's surface (Eq. 3): within
  // surface_tolerance of its radius, no other member's (but a piece on its
  // axis), and with a radial normal when normals are given
  std::vector<double> SurfaceProjections(const SlidMember& sm,
                                         const std::vector<int>& box, double s,
                                         double sign) const {
    std::vector<double> d;
    d.reserve(box.size());
    const Eigen::Isometry3d X_MW = sm.X_WM.inverse();
    for (int j : box) {
      if (owner_[j] >= 0 && !sm.same[owner_[j]]) continue;
      const Eigen::Vector3d p_M =
          X_MW * cloud_->points[j].getVector3fMap().cast<double>();
      if (std::abs(p_M.head<2>().norm() - sm.member->radius) >
          options_.surface_tolerance) {
        continue;
      }
      if (!normals_.empty()) {
        const Eigen::Vector3f& n = normals_[j];
        // the normal of a point on this member's surface is radial
        const Eigen::Vector3d radial_W =
            sm.X_WM.linear() *
            Eigen::Vector3d(p_M.x(), p_M.y(), 0.0).normalized();
        if (n.allFinite() &&
            std::abs(n.cast<double>().dot(radial_W)) < min_radial_) {
          continue;
        }
      }
      d.push_back(std::max(0.0, sign * (p_M.z() - s)));
    }
    return d;
  }
};

// the arc of the cross-section (in M) that the points cover, in 10° bins of
// at least 3 points: what tells a radius from the axis's depth
double CoveredArc(const PclCloud& cloud, const pcl::Indices& points,
                  const Eigen::Isometry3d& X_MW) {
  std::array<int, 36> bins{};
  for (auto j : points) {
    const Eigen::Vector3d p_M =
        X_MW * cloud.points[j].getVector3fMap().cast<double>();
    const double phi = std::atan2(p_M.y(), p_M.x()) + M_PI;  // 0..2π
    ++bins[std::min<size_t>(35, static_cast<size_t>(phi / (M_PI / 18)))];
  }
  return (M_PI / 18) *
         static_cast<double>(std::count_if(bins.begin(), bins.end(),
                                           [](int n) { return n >= 3; }));
}

// the points' principal axis (their spread along a long member dwarfs the
// cross-section's) as direction `v`, through `p0` on the old axis (a, u) at
// their centroid
void PrincipalAxis(const PclCloud& cloud, const pcl::Indices& points,
                   const Eigen::Vector3d& a, const Eigen::Vector3d& u,
                   Eigen::Vector3d* p0, Eigen::Vector3d* v) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (auto j : points) c += cloud.points[j].getVector3fMap().cast<double>();
  c /= static_cast<double>(points.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (auto j : points) {
    const Eigen::Vector3d d =
        cloud.points[j].getVector3fMap().cast<double>() - c;
    cov += d * d.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  *v = eig.eigenvectors().col(2);
  *p0 = a + (c - a).dot(u) * u;
}

// true when the refit `fit` of member m left it: tilted by more than
// refit_max_tilt, or its axis or radius moved by more than refit_band
bool LeftMember(const models::Member& m, const models::Member& fit,
                const TemOptions& options) {
  const Eigen::Vector3d mid = 0.5 * (m.a + m.b);
  const Eigen::Vector3d v = fit.Direction();
  const Eigen::Vector3d off = (mid - fit.a) - (mid - fit.a).dot(v) * v;
  return std::acos(std::min(1.0, std::abs(v.dot(m.Direction())))) >
             options.refit_max_tilt ||
         off.norm() > options.refit_band ||
         std::abs(fit.radius - m.radius) > options.refit_band;
}

// Least-squares refit of merged members (TemOptions::refit_*). A class,
// because every step reads the same cloud, normals, point owners and
// options.
class Refitter : SurfaceReader {
 public:
  using SurfaceReader::SurfaceReader;

  // Refits member m to the points of the cloud within the band of its
  // surface along its length, not owned by an initial member outside `own`
  // (owner[j] < 0 or own[owner[j]]), with a radial normal when normals are
  // given. Returns false (m unchanged) when there are too few points or the
  // fit moves too far.
  bool Refit(const std::vector<bool>& own, models::Member* m) const {
    models::Member fit = *m;
    double band = options_.refit_band;
    for (int it = 0; it < options_.refit_iterations; ++it, band /= 2) {
      if (!Step(own, band, &fit)) return false;
    }
    // reject a fit that left the member
    if (LeftMember(*m, fit, options_)) return false;
    *m = fit;
    return true;
  }

 private:
  // one iteration with this band: `fit` moves onto the optimised axis;
  // false when there are too few points or the optimisation fails
  bool Step(const std::vector<bool>& own, double band,
            models::Member* fit) const {
    const Eigen::Isometry3d X_WM = MemberFrame(*fit);
    const Eigen::Isometry3d X_MW = X_WM.inverse();
    const pcl::Indices inliers = SurfacePoints(own, *fit, X_WM, X_MW, band);
    if (inliers.size() < 50) return false;
    pcl::SampleConsensusModelCylinder<pcl::PointXYZ, pcl::Normal> model(cloud_);
    const Eigen::Vector3d u = fit->Direction();
    Eigen::VectorXf coefficients(7);
    coefficients << fit->a.cast<float>(), u.cast<float>(),
        static_cast<float>(fit->radius);
    Eigen::VectorXf optimized;
    model.optimizeModelCoefficients(inliers, coefficients, optimized);
    if (optimized.size() != 7 || !optimized.allFinite()) return false;
    Eigen::Vector3d p0 = optimized.head<3>().cast<double>();
    Eigen::Vector3d v = optimized.segment<3>(3).cast<double>().normalized();
    double radius = std::abs(static_cast<double>(optimized[6]));
    if (CoveredArc(*cloud_, inliers, X_MW) < options_.refit_min_arc &&
        std::abs(radius - fit->radius) > options_.refit_max_radius_change) {
      // the surface seen is too narrow an arc to tell the radius from the
      // axis depth: keep both, take only the direction of the surface
      // points' principal axis, through the old axis at their centroid
      PrincipalAxis(*cloud_, inliers, fit->a, u, &p0, &v);
      radius = fit->radius;
    }
    if (v.dot(u) < 0) v = -v;
    // the old ends projected onto the new axis
    models::Member next = *fit;
    next.a = p0 + (fit->a - p0).dot(v) * v;
    next.b = p0 + (fit->b - p0).dot(v) * v;
    next.radius = radius;
    *fit = next;
    return true;
  }

  // the cloud's points within `band` of fit's surface along its length,
  // not another member's, with a radial normal when normals are given
  pcl::Indices SurfacePoints(const std::vector<bool>& own,
                             const models::Member& fit,
                             const Eigen::Isometry3d& X_WM,
                             const Eigen::Isometry3d& X_MW, double band) const {
    const double reach = fit.radius + band;
    const std::vector<int> box =
        Crop(cloud_, X_WM, {-reach, -reach, 0.0}, {reach, reach, fit.Length()});
    pcl::Indices inliers;
    for (int j : box) {
      if (owner_[j] >= 0 && !own[owner_[j]]) continue;
      const Eigen::Vector3d p_M =
          X_MW * cloud_->points[j].getVector3fMap().cast<double>();
      const double rho = p_M.head<2>().norm();
      if (std::abs(rho - fit.radius) > band || !(rho > 0)) continue;
      if (!normals_.empty() && normals_[j].allFinite()) {
        const Eigen::Vector3d radial_W =
            X_WM.linear() * Eigen::Vector3d(p_M.x(), p_M.y(), 0.0) / rho;
        if (std::abs(normals_[j].cast<double>().dot(radial_W)) < min_radial_)
          continue;
      }
      inliers.push_back(j);
    }
    return inliers;
  }
};

// True when the gap between p and q along p's axis shows nothing: of the
// points of `cloud` within `reach` of the axis, the gap (less one
// density_bin at each end, the sparse fringe that TEM's density rule left
// past each piece's end) holds fewer per density_bin than min_density × the
// median bin count of the pieces' own stretch. A seen linker's faces are as
// dense as a member's surface. False when the spans overlap.
bool GapUnseen(const PclCloud::ConstPtr& cloud, const models::Member& p,
               const models::Member& q, double reach,
               const TemOptions& options) {
  const Eigen::Vector3d u = p.Direction();
  const double s1 = (q.a - p.a).dot(u), s2 = (q.b - p.a).dot(u);
  double gap_lo = 0, gap_hi = 0;  // the gap along p's axis, from p.a
  if (std::min(s1, s2) > p.Length()) {
    gap_lo = p.Length();
    gap_hi = std::min(s1, s2);
  } else if (std::max(s1, s2) < 0) {
    gap_lo = std::max(s1, s2);
    gap_hi = 0;
  } else {
    return false;
  }
  const double bin = options.density_bin;
  const double inner = gap_hi - gap_lo - 2 * bin;  // the gap less its fringes
  if (!(inner > 0)) return true;  // all fringe: nothing seen between
  const double from = std::min({0.0, s1, s2});
  const double to = std::max({p.Length(), s1, s2});
  const Eigen::Isometry3d X_WM = MemberFrame(p);
  const Eigen::Isometry3d X_MW = X_WM.inverse();
  std::vector<double> pieces;
  size_t in_gap = 0;
  for (int j : Crop(cloud, X_WM, {-reach, -reach, from}, {reach, reach, to})) {
    const double z =
        (X_MW * cloud->points[j].getVector3fMap().cast<double>()).z();
    if (z < gap_lo || z > gap_hi) {
      pieces.push_back(z - from);
    } else if (z > gap_lo + bin && z < gap_hi - bin) {
      ++in_gap;
    }
  }
  const double per_bin = static_cast<double>(in_gap) * bin / inner;
  return per_bin < options.min_density * MedianBinCount(pieces, bin);
}

// Merges pieces on one axis across gaps the scan never saw
// (TemOptions::bridge_*), pair by pair until none is left; `from` follows.
void BridgeUnseenGaps(const PclCloud::ConstPtr& cloud,
                      const TemOptions& options,
                      std::vector<models::Member>* members,
                      std::vector<std::vector<size_t>>* from) {
  TemOptions rule = options;
  rule.merge_gap = options.bridge_gap;
  for (bool changed = options.bridge_gap > 0; changed;) {
    changed = false;
    for (size_t i = 0; i < members->size() && !changed; ++i) {
      for (size_t j = i + 1; j < members->size() && !changed; ++j) {
        const models::Member& p = (*members)[i];
        const models::Member& q = (*members)[j];
        if (!PiecesOfOneMember(p, q, rule)) continue;
        const models::Member& longer = p.Length() >= q.Length() ? p : q;
        const models::Member& shorter = &longer == &p ? q : p;
        const double reach =
            std::max(p.radius, q.radius) + options.bridge_margin;
        if (!GapUnseen(cloud, longer, shorter, reach, options)) continue;
        TemOptions join = rule;
        join.merge_gap = std::numeric_limits<double>::infinity();
        (*members)[i] = MergeMembers({p, q}, join).front();
        (*from)[i].insert((*from)[i].end(), (*from)[j].begin(),
                          (*from)[j].end());
        std::sort((*from)[i].begin(), (*from)[i].end());
        members->erase(members->begin() + static_cast<std::ptrdiff_t>(j));
        from->erase(from->begin() + static_cast<std::ptrdiff_t>(j));
        changed = true;
      }
    }
  }
}

// refits each merged member over its whole length (members[k] is made of
// the initial members from[k]) and records the mean change in `result`
void RefitMembers(const Refitter& refitter,
                  const std::vector<std::vector<size_t>>& from,
                  size_t initial_count, const TemOptions& options,
                  TemResult* result) {
  for (size_t k = 0; k < result->members.size() && options.refit_iterations > 0;
       ++k) {
    std::vector<bool> own(initial_count, false);
    for (size_t j : from[k]) own[j] = true;
    models::Member m = result->members[k];
    if (refitter.Refit(own, &m)) {
      const models::Member& old = result->members[k];
      const Eigen::Vector3d mid = 0.5 * (old.a + old.b);
      const Eigen::Vector3d v = m.Direction();
      result->refit_axis_shift += ((mid - m.a) - (mid - m.a).dot(v) * v).norm();
      result->refit_radius_change += std::abs(m.radius - old.radius);
      ++result->refitted;
      result->members[k] = m;
    }
  }
  if (result->refitted > 0) {
    result->refit_axis_shift /= result->refitted;
    result->refit_radius_change /= result->refitted;
  }
}

}  // namespace

std::string FreeMemberId(const std::vector<models::Member>& members) {
  for (size_t k = 0;; ++k) {
    const std::string id = fmt::format("m{}", k);
    if (std::none_of(members.begin(), members.end(),
                     [&](const models::Member& m) { return m.id == id; }))
      return id;
  }
}

namespace {

// Moves the members of `rest` that are pieces of the held member `h` (on
// its axis: within max(merge_distance, the sum of the radii); spans
// overlapping or within merge_gap) into `replaced`, until none is left, and
// stretches h along its own axis over them
void AbsorbPieces(const TemOptions& options, models::Member* h,
                  std::vector<models::Member>* rest,
                  std::vector<models::Member>* replaced) {
  const Eigen::Vector3d u = h->Direction();
  for (bool changed = true; changed;) {
    changed = false;
    for (size_t i = 0; i < rest->size() && !changed; ++i) {
      const models::Member& m = (*rest)[i];
      TemOptions rule = options;
      rule.merge_distance =
          std::max(options.merge_distance, h->radius + m.radius);
      if (!PiecesOfOneMember(*h, m, rule)) continue;
      double lo = 0, hi = h->Length();
      for (const Eigen::Vector3d& e : {m.a, m.b}) {
        lo = std::min(lo, (e - h->a).dot(u));
        hi = std::max(hi, (e - h->a).dot(u));
      }
      const Eigen::Vector3d a = h->a;
      h->a = a + lo * u;
      h->b = a + hi * u;
      replaced->push_back(m);
      rest->erase(rest->begin() + static_cast<std::ptrdiff_t>(i));
      changed = true;
    }
  }
}

void ValidateHeld(const HeldGrasp& held) {
  if (!held.centre.allFinite() || !held.direction.allFinite() ||
      !(held.direction.norm() > 0.5)) {
    throw std::invalid_argument(
        "AddHeldMember: the grasp centre and direction must be finite, the "
        "direction a unit vector");
  }
  if (!(held.radius > 0) || !(held.half_width > 0) || !(held.hidden >= 0) ||
      !std::isfinite(held.radius + held.half_width + held.hidden)) {
    throw std::invalid_argument(fmt::format(
        "AddHeldMember: radius = {}, half_width = {}, hidden = {}; expected "
        "radius > 0, half_width > 0, hidden >= 0 (m)",
        held.radius, held.half_width, held.hidden));
  }
}

}  // namespace

HeldMemberResult AddHeldMember(const PointCloud& cloud,
                               const std::vector<models::Member>& members,
                               const HeldGrasp& held, const TemOptions& options,
                               const std::vector<Eigen::Vector3f>& normals) {
  options.Validate();
  ValidateHeld(held);
  if (!normals.empty() && normals.size() != cloud.size()) {
    throw std::invalid_argument(
        fmt::format("AddHeldMember: {} normals for {} points", normals.size(),
                    cloud.size()));
  }
  HeldMemberResult result;
  result.offset_before = std::numeric_limits<double>::infinity();
  for (const models::Member& m : members) {
    result.offset_before =
        std::min(result.offset_before, models::DistanceToAxis(held.centre, m));
  }
  const Eigen::Vector3d u = held.direction.normalized();
  models::Member h;
  h.radius = held.radius;
  h.a = held.centre - held.half_width * u;
  h.b = held.centre + held.half_width * u;
  // the surface past the jaws, as TEM's boxes slide (the reach of a piece
  // as long as the jaws and both shadows)
  if (!cloud.empty()) {
    const std::vector<int> owner(cloud.size(), -1);
    const Slider slider(internal::ToPcl(cloud.points), normals, owner, options);
    double s_a = 0, s_b = 0;
    slider.SlideHeld(h, held.hidden, options.lambda * held.hidden, &s_a, &s_b);
    const models::Member seed = h;
    h.a = seed.PointAt(s_a);
    h.b = seed.PointAt(s_b);
  }
  // the modelled pieces of the held member
  std::vector<models::Member> rest = members;
  std::vector<models::Member> replaced;
  AbsorbPieces(options, &h, &rest, &replaced);
  const models::Member* longest = nullptr;
  for (const models::Member& m : replaced) {
    if (!longest || m.Length() > longest->Length()) longest = &m;
    result.replaced.push_back(m.id);
  }
  result.added = replaced.empty();
  h.id = longest ? longest->id : FreeMemberId(members);
  result.members = std::move(rest);
  result.held = result.members.size();
  result.members.push_back(h);
  return result;
}

std::vector<int> CropOrientedBox(const PointCloud& cloud,
                                 const Eigen::Isometry3d& X_WB,
                                 const Eigen::Vector3d& min,
                                 const Eigen::Vector3d& max) {
  return Crop(internal::ToPcl(cloud.points), X_WB, min, max);
}

std::vector<models::Member> DropJointPieces(
    const std::vector<models::Member>& members, double reach,
    std::vector<size_t>* kept) {
  std::vector<models::Member> out;
  if (kept) kept->clear();
  for (size_t i = 0; i < members.size(); ++i) {
    const models::Member& m = members[i];
    bool piece = false;
    for (size_t j = 0; j < members.size() && reach > 0 && !piece; ++j) {
      if (j == i) continue;
      for (const Eigen::Vector3d& end : {members[j].a, members[j].b}) {
        piece = piece ||
                ((m.a - end).norm() <= reach && (m.b - end).norm() <= reach);
      }
    }
    if (piece) continue;
    out.push_back(m);
    if (kept) kept->push_back(i);
  }
  return out;
}

bool Doubles(const models::Member& shorter, const models::Member& longer) {
  const double length = longer.Length();
  const Eigen::Vector3d u = longer.Direction();
  const Eigen::Vector3d d = shorter.b - shorter.a;
  const double ta = (shorter.a - longer.a).dot(u);
  const double tb = (shorter.b - longer.a).dot(u);
  const double lo = std::max(0.0, std::min(ta, tb));
  const double hi = std::min(length, std::max(ta, tb));
  if (!(hi - lo >= 0.5 * shorter.Length()) || tb == ta) return false;
  // shorter's axis where it projects to t on longer's, off longer's line
  const auto off = [&](double t) {
    const Eigen::Vector3d x = shorter.a + (t - ta) / (tb - ta) * d;
    const Eigen::Vector3d r = x - longer.a;
    return (r - r.dot(u) * u).norm();
  };
  const double reach = shorter.radius + longer.radius;
  return off(lo) < reach && off(hi) < reach;
}

namespace {

// A joint where another member ends at a member's axis: its arc length
// along the member and the half-width of the gap it leaves there.
struct JointCut {
  double at;
  double half_gap;
};

// Where `other` ends at `m`'s axis (TemOptions::split_distance), anywhere
// along its line; none when they are parallel, their axes pass apart, or
// `other` does not end short of the joint (it crosses it, or ends farther).
std::optional<JointCut> JointOn(const models::Member& m,
                                const models::Member& other,
                                double split_distance) {
  const Eigen::Vector3d u = m.Direction();
  const Eigen::Vector3d v = other.Direction();
  const double c = u.dot(v);
  if (std::abs(c) > std::cos(M_PI / 6)) return std::nullopt;
  // the nearest points of the two lines, m.a + s·u and other.a + t·v
  const Eigen::Vector3d w = m.a - other.a;
  const double s = (c * v.dot(w) - u.dot(w)) / (1 - c * c);
  const double t = v.dot(w) + s * c;
  const Eigen::Vector3d gap = (m.a + s * u) - (other.a + t * v);
  if (gap.norm() > m.radius + other.radius) return std::nullopt;
  const double length = other.Length();
  const double short_of_it = t <= 0 ? -t : t - length;
  if (short_of_it < 0 || short_of_it > split_distance) return std::nullopt;
  return JointCut{s, short_of_it};
}

// `m` cut at the joints `cuts` (in any order), each part at least
// `min_part`: a joint that would leave a shorter one is not cut
std::vector<models::Member> CutAt(const models::Member& m,
                                  std::vector<JointCut> cuts, double min_part) {
  std::sort(cuts.begin(), cuts.end(),
            [](const JointCut& x, const JointCut& y) { return x.at < y.at; });
  const double length = m.Length();
  std::vector<models::Member> parts;
  double start = 0;  // of the part not cut off yet
  for (const JointCut& cut : cuts) {
    if (cut.at - cut.half_gap - start < min_part ||
        length - (cut.at + cut.half_gap) < min_part) {
      continue;
    }
    models::Member part = m;
    part.a = m.PointAt(start);
    part.b = m.PointAt(cut.at - cut.half_gap);
    parts.push_back(part);
    start = cut.at + cut.half_gap;
  }
  models::Member last = m;
  last.a = m.PointAt(start);
  parts.push_back(last);
  return parts;
}

}  // namespace

std::vector<models::Member> SplitAtJoints(
    const std::vector<models::Member>& members, double split_distance,
    double min_part, std::vector<size_t>* from) {
  std::vector<models::Member> out;
  if (from) from->clear();
  for (size_t i = 0; i < members.size(); ++i) {
    std::vector<JointCut> cuts;
    for (size_t j = 0; j < members.size() && split_distance > 0; ++j) {
      if (j == i) continue;
      const auto cut = JointOn(members[i], members[j], split_distance);
      if (cut) cuts.push_back(*cut);
    }
    for (const models::Member& part : CutAt(members[i], cuts, min_part)) {
      out.push_back(part);
      if (from) from->push_back(i);
    }
  }
  return out;
}

namespace {

// the members that double a longer one (Doubles) other than those `gone`,
// each tested against the others as given; of two of one length the later
// goes
std::vector<bool> DoubledMembers(const std::vector<models::Member>& members,
                                 const std::vector<bool>& gone) {
  std::vector<bool> doubled(members.size(), false);
  for (size_t i = 0; i < members.size(); ++i) {
    for (size_t j = 0; j < members.size() && !doubled[i]; ++j) {
      const double li = members[i].Length(), lj = members[j].Length();
      if (j == i || gone[j] || lj < li || (lj == li && j > i)) continue;
      doubled[i] = Doubles(members[i], members[j]);
    }
  }
  return doubled;
}

// pieces of joints and doubled members go from `result`, listed in its
// joint_pieces and doubled; the members left are numbered afresh
void DropNonMembers(const TemOptions& options, TemResult* result) {
  std::vector<size_t> kept;
  DropJointPieces(result->members, options.joint_reach, &kept);
  std::vector<bool> piece(result->members.size(), true);
  for (size_t k : kept) piece[k] = false;
  const std::vector<bool> doubled = options.drop_doubled
                                        ? DoubledMembers(result->members, piece)
                                        : std::vector<bool>(piece.size());
  std::vector<models::Member> members;
  std::vector<std::vector<std::string>> merged_from;
  for (size_t k = 0; k < result->members.size(); ++k) {
    if (piece[k]) {
      result->joint_pieces.push_back(result->members[k]);
    } else if (doubled[k]) {
      result->doubled.push_back(result->members[k]);
    } else {
      members.push_back(result->members[k]);
      members.back().id = fmt::format("m{}", members.size() - 1);
      merged_from.push_back(result->merged_from[k]);
    }
  }
  result->members = std::move(members);
  result->merged_from = std::move(merged_from);
}

// members of `result` cut at joints (SplitAtJoints) are listed, as they
// were, in its `split`; the members are numbered afresh
void SplitMembersAtJoints(const TemOptions& options, TemResult* result) {
  const double min_part =
      options.joint_reach > 0 ? options.joint_reach : options.split_distance;
  std::vector<size_t> from;
  std::vector<models::Member> members =
      SplitAtJoints(result->members, options.split_distance, min_part, &from);
  std::vector<std::vector<std::string>> merged_from;
  for (size_t k = 0; k < members.size(); ++k) {
    const bool cut = (k > 0 && from[k - 1] == from[k]) ||
                     (k + 1 < members.size() && from[k + 1] == from[k]);
    if (cut && (k == 0 || from[k - 1] != from[k]))
      result->split.push_back(result->members[from[k]]);
    members[k].id = fmt::format("m{}", k);
    merged_from.push_back(result->merged_from[from[k]]);
  }
  result->members = std::move(members);
  result->merged_from = std::move(merged_from);
}

}  // namespace

TemResult CompleteMembers(const PointCloud& cloud,
                          const std::vector<models::Member>& initial,
                          const std::vector<std::vector<int>>& member_points,
                          const TemOptions& options,
                          const std::vector<Eigen::Vector3f>& normals) {
  options.Validate();
  if (!normals.empty() && normals.size() != cloud.size()) {
    throw std::invalid_argument(
        fmt::format("CompleteMembers: {} normals for {} points", normals.size(),
                    cloud.size()));
  }
  if (member_points.size() != initial.size()) {
    throw std::invalid_argument(
        fmt::format("CompleteMembers: {} point lists for {} members",
                    member_points.size(), initial.size()));
  }
  TemResult result;
  auto t0 = Clock::now();
  const PclCloud::ConstPtr pcl_cloud = internal::ToPcl(cloud.points);
  const std::vector<int> owner = PointOwners(member_points, cloud.size());

  // each initial member slid out at both ends
  const Slider slider(pcl_cloud, normals, owner, options);
  std::vector<models::Member> completed;
  for (size_t i = 0; i < initial.size(); ++i) {
    CompletionInfo info;
    completed.push_back(slider.Complete(initial, member_points[i], i, &info));
    result.completions.push_back(info);
  }
  result.seconds_sliding = Seconds(t0);

  // pieces of one member (split by occlusions or linkers) become one
  t0 = Clock::now();
  std::vector<std::vector<size_t>> from;
  result.members = MergeMembers(completed, options, &from);
  BridgeUnseenGaps(pcl_cloud, options, &result.members, &from);
  for (size_t k = 0; k < result.members.size(); ++k) {
    result.members[k].id = fmt::format("m{}", k);
    std::vector<std::string> ids;
    for (size_t j : from[k]) ids.push_back(initial[j].id);
    result.merged_from.push_back(ids);
  }
  result.seconds_merging = Seconds(t0);

  // least-squares refit of each merged member over its whole length
  t0 = Clock::now();
  RefitMembers(Refitter(pcl_cloud, normals, owner, options), from,
               initial.size(), options, &result);
  result.seconds_refit = Seconds(t0);

  DropNonMembers(options, &result);
  SplitMembersAtJoints(options, &result);
  return result;
}

}  // namespace climb::tem
