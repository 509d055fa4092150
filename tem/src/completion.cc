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

// Least-squares refit of member m (TemOptions::refit_*): the points of
// `cloud` within the band of its surface along its length, not owned by an
// initial member outside `own` (owner[j] < 0 or own[owner[j]]), with a
// radial normal when normals are given. Returns false (m unchanged) when
// there are too few points or the fit moves too far.
bool Refit(const PclCloud::ConstPtr& cloud,
           const std::vector<Eigen::Vector3f>& normals,
           const std::vector<int>& owner, const std::vector<bool>& own,
           const TemOptions& options, models::Member* m) {
  const double min_radial = std::cos(options.normal_tolerance);
  models::Member fit = *m;
  double band = options.refit_band;
  for (int it = 0; it < options.refit_iterations; ++it, band /= 2) {
    const Eigen::Isometry3d X_WM = MemberFrame(fit);
    const double reach = fit.radius + band;
    const std::vector<int> box =
        Crop(cloud, X_WM, {-reach, -reach, 0.0}, {reach, reach, fit.Length()});
    const Eigen::Isometry3d X_MW = X_WM.inverse();
    pcl::Indices inliers;
    for (int j : box) {
      if (owner[j] >= 0 && !own[owner[j]]) continue;
      const Eigen::Vector3d p_M =
          X_MW * cloud->points[j].getVector3fMap().cast<double>();
      const double rho = p_M.head<2>().norm();
      if (std::abs(rho - fit.radius) > band || !(rho > 0)) continue;
      if (!normals.empty() && normals[j].allFinite()) {
        const Eigen::Vector3d radial_W =
            X_WM.linear() * Eigen::Vector3d(p_M.x(), p_M.y(), 0.0) / rho;
        if (std::abs(normals[j].cast<double>().dot(radial_W)) < min_radial)
          continue;
      }
      inliers.push_back(j);
    }
    if (inliers.size() < 50) return false;
    pcl::SampleConsensusModelCylinder<pcl::PointXYZ, pcl::Normal> model(cloud);
    const Eigen::Vector3d u = fit.Direction();
    Eigen::VectorXf coefficients(7);
    coefficients << fit.a.cast<float>(), u.cast<float>(),
        static_cast<float>(fit.radius);
    Eigen::VectorXf optimized;
    model.optimizeModelCoefficients(inliers, coefficients, optimized);
    if (optimized.size() != 7 || !optimized.allFinite()) return false;
    Eigen::Vector3d p0 = optimized.head<3>().cast<double>();
    Eigen::Vector3d v = optimized.segment<3>(3).cast<double>().normalized();
    double radius = std::abs(static_cast<double>(optimized[6]));
    // the arc of the cross-section the points cover, in 10° bins
    std::array<int, 36> bins{};
    for (auto j : inliers) {
      const Eigen::Vector3d p_M =
          X_MW * cloud->points[j].getVector3fMap().cast<double>();
      const double phi = std::atan2(p_M.y(), p_M.x()) + M_PI;  // 0..2π
      ++bins[std::min<size_t>(35, static_cast<size_t>(phi / (M_PI / 18)))];
    }
    const double arc = (M_PI / 18) * static_cast<double>(std::count_if(
                                         bins.begin(), bins.end(),
                                         [](int n) { return n >= 3; }));
    if (arc < options.refit_min_arc &&
        std::abs(radius - fit.radius) > options.refit_max_radius_change) {
      // the surface seen is too narrow an arc to tell the radius from the
      // axis depth: keep both, take only the direction of the surface
      // points' principal axis (their spread along a long member dwarfs
      // the cross-section's), through the old axis at their centroid
      Eigen::Vector3d c = Eigen::Vector3d::Zero();
      for (auto j : inliers)
        c += cloud->points[j].getVector3fMap().cast<double>();
      c /= static_cast<double>(inliers.size());
      Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
      for (auto j : inliers) {
        const Eigen::Vector3d d =
            cloud->points[j].getVector3fMap().cast<double>() - c;
        cov += d * d.transpose();
      }
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
      v = eig.eigenvectors().col(2);
      p0 = fit.a + (c - fit.a).dot(u) * u;
      radius = fit.radius;
    }
    if (v.dot(u) < 0) v = -v;
    // the old ends projected onto the new axis
    models::Member next = fit;
    next.a = p0 + (fit.a - p0).dot(v) * v;
    next.b = p0 + (fit.b - p0).dot(v) * v;
    next.radius = radius;
    fit = next;
  }
  // reject a fit that left the member
  const Eigen::Vector3d mid = 0.5 * (m->a + m->b);
  const Eigen::Vector3d v = fit.Direction();
  const Eigen::Vector3d off = (mid - fit.a) - (mid - fit.a).dot(v) * v;
  if (std::acos(std::min(1.0, std::abs(v.dot(m->Direction())))) >
          options.refit_max_tilt ||
      off.norm() > options.refit_band ||
      std::abs(fit.radius - m->radius) > options.refit_band) {
    return false;
  }
  *m = fit;
  return true;
}

}  // namespace

std::vector<int> CropOrientedBox(const PointCloud& cloud,
                                 const Eigen::Isometry3d& X_WB,
                                 const Eigen::Vector3d& min,
                                 const Eigen::Vector3d& max) {
  return Crop(internal::ToPcl(cloud.points), X_WB, min, max);
}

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
  const double min_radial = std::cos(options.normal_tolerance);
  if (member_points.size() != initial.size()) {
    throw std::invalid_argument(
        fmt::format("CompleteMembers: {} point lists for {} members",
                    member_points.size(), initial.size()));
  }
  TemResult result;
  auto t0 = Clock::now();
  const PclCloud::ConstPtr pcl_cloud = internal::ToPcl(cloud.points);
  // which initial member owns each point (−1: none)
  std::vector<int> owner(cloud.size(), -1);
  for (size_t i = 0; i < member_points.size(); ++i) {
    for (int j : member_points[i]) {
      if (j >= 0 && static_cast<size_t>(j) < owner.size()) owner[j] = int(i);
    }
  }
  std::vector<models::Member> completed;
  for (size_t i = 0; i < initial.size(); ++i) {
    // the initial members whose points may continue this one: itself and
    // the pieces on its axis
    std::vector<bool> same(initial.size(), false);
    for (size_t k = 0; k < initial.size(); ++k) {
      same[k] = k == i ||
                AxesCoincide(initial[i], initial[k], options.merge_distance);
    }
    const models::Member& m = initial[i];
    CompletionInfo info;
    info.initial_id = m.id;
    const double length = m.Length();
    if (!(length > 0)) {
      completed.push_back(m);
      result.completions.push_back(info);
      continue;
    }
    const Eigen::Isometry3d X_WM = MemberFrame(m);
    const Section section =
        CrossSection(*pcl_cloud, member_points[i], X_WM.inverse(), m.radius,
                     options.box_margin);
    // Eq. 2, m = λb − a and n = λa − b, read in the member's frame with its
    // origin at the midpoint of a and b (the only reading that does not
    // depend on where W's origin is): m − c = (λ + 1)(b − c), so each slid
    // box reaches λ·L/2 past the current end, and n mirrors it past a
    const double reach = options.lambda * length / 2.0;
    // the member's own points per bin
    const double own_per_bin = static_cast<double>(member_points[i].size()) /
                               length * options.density_bin;
    // one end: `sign` +1 slides past b (s = L), −1 past a (s = 0); s is the
    // current end along M's z, D = sign·(z − s) ≥ 0 (Eq. 3)
    const auto slide = [&](double s, double sign, int* slides,
                           size_t* collected) {
      for (int k = 0; k < options.max_slides; ++k) {
        const double z0 = sign > 0 ? s : s - reach;
        const double z1 = sign > 0 ? s + reach : s;
        const std::vector<int> box =
            Crop(pcl_cloud, X_WM, {section.x0, section.y0, z0},
                 {section.x1, section.y1, z1});
        std::vector<double> d;
        d.reserve(box.size());
        const Eigen::Isometry3d X_MW = X_WM.inverse();
        for (int j : box) {
          if (owner[j] >= 0 && !same[owner[j]]) continue;
          const Eigen::Vector3d p_M =
              X_MW * pcl_cloud->points[j].getVector3fMap().cast<double>();
          if (std::abs(p_M.head<2>().norm() - m.radius) >
              options.surface_tolerance) {
            continue;
          }
          if (!normals.empty()) {
            const Eigen::Vector3f& n = normals[j];
            // the normal of a point on this member's surface is radial
            const Eigen::Vector3d radial_W =
                X_WM.linear() *
                Eigen::Vector3d(p_M.x(), p_M.y(), 0.0).normalized();
            if (n.allFinite() &&
                std::abs(n.cast<double>().dot(radial_W)) < min_radial) {
              continue;
            }
          }
          d.push_back(std::max(0.0, sign * (p_M.z() - s)));
        }
        // sparse bins are stray points: below min_density × the member's
        // own density (from its initial points, or from this box's median
        // bin when that is higher: the initial run of a member seen at a
        // grazing angle is sparser than its continuation)
        d = KeepDense(
            std::move(d), options.density_bin,
            options.min_density *
                std::max(own_per_bin, MedianBinCount(d, options.density_bin)));
        const GapEndpoint end =
            FindGapEndpoint(d, options.epsilon, options.min_gap, reach,
                            options.repeat_gap_rule);
        ++*slides;
        for (double dj : d) *collected += dj <= end.distance ? 1 : 0;
        // step 7: the new end is marked as e and the next box starts there
        s += sign * end.distance;
        if (!end.reached_box_end) break;
      }
      return s;
    };
    const double s_b =
        slide(length, +1.0, &info.slides_b, &info.points_collected);
    const double s_a = slide(0.0, -1.0, &info.slides_a, &info.points_collected);
    info.extended_a = -s_a;
    info.extended_b = s_b - length;
    models::Member out = m;
    out.a = m.a + s_a * m.Direction();
    out.b = m.a + s_b * m.Direction();
    completed.push_back(out);
    result.completions.push_back(info);
  }
  result.seconds_sliding = Seconds(t0);

  // pieces of one member (split by occlusions or linkers) become one
  t0 = Clock::now();
  std::vector<std::vector<size_t>> from;
  result.members = MergeMembers(completed, options, &from);
  for (size_t k = 0; k < result.members.size(); ++k) {
    result.members[k].id = fmt::format("m{}", k);
    std::vector<std::string> ids;
    for (size_t j : from[k]) ids.push_back(initial[j].id);
    result.merged_from.push_back(ids);
  }
  result.seconds_merging = Seconds(t0);

  // least-squares refit of each merged member over its whole length
  t0 = Clock::now();
  for (size_t k = 0; k < result.members.size() && options.refit_iterations > 0;
       ++k) {
    std::vector<bool> own(initial.size(), false);
    for (size_t j : from[k]) own[j] = true;
    models::Member m = result.members[k];
    if (Refit(pcl_cloud, normals, owner, own, options, &m)) {
      const models::Member& old = result.members[k];
      const Eigen::Vector3d mid = 0.5 * (old.a + old.b);
      const Eigen::Vector3d v = m.Direction();
      result.refit_axis_shift += ((mid - m.a) - (mid - m.a).dot(v) * v).norm();
      result.refit_radius_change += std::abs(m.radius - old.radius);
      ++result.refitted;
      result.members[k] = m;
    }
  }
  if (result.refitted > 0) {
    result.refit_axis_shift /= result.refitted;
    result.refit_radius_change /= result.refitted;
  }
  result.seconds_refit = Seconds(t0);
  return result;
}

}  // namespace climb::tem
