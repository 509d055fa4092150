// Initial modelling (TPEA): RANSAC planes out, normals, RANSAC cylinders one
// after another, each cylinder's inliers split into runs along its axis.
#include <fmt/format.h>
#include <pcl/features/normal_3d_omp.h>
#include <pcl/filters/extract_indices.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/extract_clusters.h>
#include <pcl/segmentation/sac_segmentation.h>
#include <pcl/surface/convex_hull.h>
#include <pcl/surface/mls.h>

#include <algorithm>
#include <chrono>
#include <climits>
#include <cmath>
#include <limits>
#include <numeric>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "pcl_conversions.h"
#include "shape_fit.h"
#include "tem/modelling.h"
#include "voxel.h"

namespace climb::tem {
namespace {

using Clock = std::chrono::steady_clock;
using PclCloud = pcl::PointCloud<pcl::PointXYZ>;
using Normals = pcl::PointCloud<pcl::Normal>;

double Seconds(Clock::time_point since) {
  return std::chrono::duration<double>(Clock::now() - since).count();
}

bool FiniteNormal(const pcl::Normal& n) {
  return std::isfinite(n.normal_x) && std::isfinite(n.normal_y) &&
         std::isfinite(n.normal_z);
}

// the indices of `pool` not in `drop` (both sorted)
std::vector<int> Without(const std::vector<int>& pool, std::vector<int> drop) {
  std::sort(drop.begin(), drop.end());
  std::vector<int> out;
  out.reserve(pool.size());
  std::set_difference(pool.begin(), pool.end(), drop.begin(), drop.end(),
                      std::back_inserter(out));
  return out;
}

// the share of the 5 cm cells within the convex hull of the inliers' cells
// (in the plane) that hold an inlier. The hull does not depend on how the
// plane's axes are drawn (a bounding rectangle does: a band of ground seen
// along a diagonal fills a third of its rectangle), and the ground seen
// from an arc of views fills most of its hull while a truss face's members
// fill little of theirs.
double PlaneFill(const PclCloud& cloud, const std::vector<int>& inliers,
                 const Eigen::Vector4d& plane) {
  constexpr double kCell = 0.05;
  if (inliers.empty()) return 0.0;
  const Eigen::Vector3d n = plane.head<3>().normalized();
  const Eigen::Vector3d e1 = n.unitOrthogonal(), e2 = n.cross(e1);
  std::vector<std::pair<long, long>> cells;
  cells.reserve(inliers.size());
  for (int i : inliers) {
    const Eigen::Vector3d p = cloud.points[i].getVector3fMap().cast<double>();
    cells.emplace_back(std::lround(std::floor(p.dot(e1) / kCell)),
                       std::lround(std::floor(p.dot(e2) / kCell)));
  }
  std::sort(cells.begin(), cells.end());
  cells.erase(std::unique(cells.begin(), cells.end()), cells.end());
  // the hull of the cells' squares: their corners, in cell units about the
  // first cell (small numbers for qhull's floats)
  auto corners = pcl::make_shared<PclCloud>();
  const auto [u0, v0] = cells.front();
  for (const auto& [u, v] : cells)
    for (const int du : {0, 1})
      for (const int dv : {0, 1})
        corners->push_back({float(u - u0 + du), float(v - v0 + dv), 0.0f});
  pcl::ConvexHull<pcl::PointXYZ> hull;
  hull.setDimension(2);
  hull.setComputeAreaVolume(true);
  hull.setInputCloud(corners);
  PclCloud boundary;
  hull.reconstruct(boundary);
  const double area = hull.getTotalArea();  // cells
  return area > 0 ? std::min(1.0, double(cells.size()) / area) : 0.0;
}

struct Run {
  std::vector<int> indices;
  double lo{0}, hi{0};
};

// the inliers' projections onto the axis without sparse bins, split where
// consecutive ones are more than run_gap apart
std::vector<Run> SplitRuns(const PclCloud& cloud, const std::vector<int>& idx,
                           const Eigen::Vector3d& p0, const Eigen::Vector3d& u,
                           const InitialOptions& o) {
  std::vector<std::pair<double, int>> t;
  t.reserve(idx.size());
  for (int i : idx) {
    const Eigen::Vector3d p = cloud.points[i].getVector3fMap().cast<double>();
    t.emplace_back((p - p0).dot(u), i);
  }
  std::sort(t.begin(), t.end());
  // bin counts and their median over the non-empty bins
  std::vector<std::pair<size_t, size_t>> bins;  // [begin, end) into t
  for (size_t i = 0; i < t.size();) {
    const double k = std::floor(t[i].first / o.run_bin);
    size_t j = i;
    while (j < t.size() && std::floor(t[j].first / o.run_bin) == k) ++j;
    bins.emplace_back(i, j);
    i = j;
  }
  std::vector<size_t> counts;
  for (const auto& [b, e] : bins) counts.push_back(e - b);
  std::vector<Run> runs;
  if (counts.empty()) return runs;
  std::nth_element(counts.begin(), counts.begin() + counts.size() / 2,
                   counts.end());
  const double min_count = o.run_density * double(counts[counts.size() / 2]);
  double last = -std::numeric_limits<double>::infinity();
  for (const auto& [b, e] : bins) {
    if (double(e - b) < min_count) continue;
    for (size_t k = b; k < e; ++k) {
      if (t[k].first - last > o.run_gap) {
        runs.push_back(Run{{}, t[k].first, t[k].first});
      }
      runs.back().indices.push_back(t[k].second);
      runs.back().hi = last = t[k].first;
    }
  }
  return runs;
}

// pool points on the surface band of an accepted run (|ρ − r| ≤ band,
// projection within the run's extent)
std::vector<int> OnSurface(const PclCloud& cloud, const std::vector<int>& pool,
                           const models::Member& m, double band) {
  std::vector<int> out;
  const Eigen::Vector3d u = m.Direction();
  const double length = m.Length();
  for (int i : pool) {
    const Eigen::Vector3d d =
        cloud.points[i].getVector3fMap().cast<double>() - m.a;
    const double s = d.dot(u);
    if (s < 0 || s > length) continue;
    if (std::abs((d - s * u).norm() - m.radius) <= band) out.push_back(i);
  }
  return out;
}

// One RANSAC fit (PCL's SACSegmentation, which seeds a new sampler in
// every call, so each fit is reproducible) of `model` to the points
// `indices` of `cloud`.
void Ransac(pcl::SacModel model, double threshold, int iterations,
            bool optimise, const PclCloud::Ptr& cloud,
            const std::vector<int>& indices, pcl::PointIndices* inliers,
            pcl::ModelCoefficients* coefficients) {
  pcl::SACSegmentation<pcl::PointXYZ> seg;
  seg.setModelType(model);
  seg.setMethodType(pcl::SAC_RANSAC);
  seg.setDistanceThreshold(threshold);
  seg.setMaxIterations(iterations);
  seg.setOptimizeCoefficients(optimise);
  seg.setInputCloud(cloud);
  seg.setIndices(pcl::make_shared<pcl::Indices>(indices));
  seg.segment(*inliers, *coefficients);
}

// planes: RANSAC, while one holds a large share of the points and fills
// its extent like a surface. Appends each removed plane to `planes` and
// returns the indices of `cloud` left over, ascending.
std::vector<int> RemovePlanes(const PclCloud::Ptr& cloud,
                              const InitialOptions& options,
                              std::vector<PlaneInfo>* planes) {
  std::vector<int> remaining(cloud->size());
  std::iota(remaining.begin(), remaining.end(), 0);
  for (int k = 0; k < options.max_planes && remaining.size() >= 3; ++k) {
    pcl::PointIndices inliers;
    pcl::ModelCoefficients coefficients;
    Ransac(pcl::SACMODEL_PLANE, options.plane_threshold,
           options.plane_iterations, true, cloud, remaining, &inliers,
           &coefficients);
    if (coefficients.values.size() != 4 ||
        static_cast<double>(inliers.indices.size()) <
            options.plane_min_share * static_cast<double>(remaining.size())) {
      break;
    }
    PlaneInfo plane;
    for (int c = 0; c < 4; ++c) plane.coefficients[c] = coefficients.values[c];
    plane.fill = PlaneFill(*cloud, inliers.indices, plane.coefficients);
    if (plane.fill < options.plane_min_fill) break;
    plane.inliers = inliers.indices.size();
    planes->push_back(plane);
    remaining = Without(remaining, inliers.indices);
  }
  return remaining;
}

// the normals of `cloud` from its k nearest neighbours (k capped at the
// point count); NaN where PCL finds too few. Empty for an empty cloud
Normals::Ptr EstimateNormals(const PclCloud::Ptr& cloud, int neighbours) {
  auto normals = pcl::make_shared<Normals>();
  if (!cloud->empty()) {
    pcl::NormalEstimationOMP<pcl::PointXYZ, pcl::Normal> estimation(2);
    estimation.setInputCloud(cloud);
    estimation.setSearchMethod(
        pcl::make_shared<pcl::search::KdTree<pcl::PointXYZ>>());
    estimation.setKSearch(
        std::min<int>(neighbours, static_cast<int>(cloud->size())));
    estimation.compute(*normals);
  }
  return normals;
}

// The cloud's points projected onto their moving-least-squares surface
// (PCL MovingLeastSquares, a 2nd-order polynomial over `radius`), in place,
// and that surface's normals; a point with too few neighbours for a fit
// keeps its place and gets a NaN normal. Single-threaded: deterministic.
Normals::Ptr SmoothWithNormals(double radius, PclCloud* cloud) {
  auto normals = pcl::make_shared<Normals>();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  normals->resize(cloud->size());
  for (pcl::Normal& n : normals->points)
    n.normal_x = n.normal_y = n.normal_z = nan;
  if (cloud->empty()) return normals;
  pcl::MovingLeastSquares<pcl::PointXYZ, pcl::PointNormal> mls;
  const PclCloud::ConstPtr input = pcl::make_shared<PclCloud>(*cloud);
  mls.setInputCloud(input);
  mls.setSearchMethod(pcl::make_shared<pcl::search::KdTree<pcl::PointXYZ>>());
  mls.setSearchRadius(radius);
  mls.setPolynomialOrder(2);
  mls.setComputeNormals(true);
  pcl::PointCloud<pcl::PointNormal> out;
  mls.process(out);
  const pcl::PointIndicesPtr from = mls.getCorrespondingIndices();
  for (size_t k = 0; k < out.size() && k < from->indices.size(); ++k) {
    const int i = from->indices[k];
    const pcl::PointNormal& p = out[k];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      continue;
    cloud->points[i].getVector3fMap() = p.getVector3fMap();
    normals->points[i].getNormalVector3fMap() = p.getNormalVector3fMap();
  }
  return normals;
}

// Cylinder extraction (the second half of TPEA): RANSAC cylinders one after
// another over a shrinking pool of points, each fit's inliers split into
// runs that become members. A class, because every step reads the same
// cloud, normals and options and writes into the same result.
class CylinderExtraction {
 public:
  CylinderExtraction(PclCloud::Ptr cloud, Normals::Ptr normals,
                     const InitialOptions& options, InitialResult* result)
      : cloud_(std::move(cloud)),
        normals_(std::move(normals)),
        options_(options),
        result_(result) {}

  // runs until a stop rule holds (result->stop_reason says which) and
  // returns the pool's points that no member took
  std::vector<int> Extract() {
    // points without a normal (too few neighbours) never enter RANSAC
    std::vector<int> pool;
    pool.reserve(cloud_->size());
    for (size_t i = 0; i < cloud_->size(); ++i) {
      if (FiniteNormal(normals_->points[i])) pool.push_back(int(i));
    }
    int rejected_in_a_row = 0;
    int iterations = options_.cylinder_iterations;
    while (true) {
      if (std::string why = StopReason(pool, rejected_in_a_row); !why.empty()) {
        result_->stop_reason = std::move(why);
        break;
      }
      pcl::PointIndices inliers;
      pcl::ModelCoefficients c;
      Fit(pool, iterations, &inliers, &c);
      if (!Found(inliers, c)) {
        if (iterations < options_.cylinder_final_iterations) {
          iterations = options_.cylinder_final_iterations;  // one more, longer
          continue;
        }
        if (!FitInClusters(pool, &inliers, &c)) {
          result_->stop_reason = fmt::format(
              "RANSAC found no cylinder with min_cylinder_points ({}) inliers "
              "among the {} points left ({} iterations), nor in any of their "
              "clusters",
              options_.min_cylinder_points, pool.size(), iterations);
          break;
        }
      }
      CylinderInfo info;
      std::vector<int> taken = TakeRuns(pool, inliers.indices, c, &info);
      // a fit without accepted runs still gives up its inliers, so that the
      // loop ends
      if (taken.empty()) taken = inliers.indices;
      iterations = options_.cylinder_iterations;
      if (info.runs > 0) {
        result_->cylinders.push_back(info);
        rejected_in_a_row = 0;
      } else {
        ++rejected_in_a_row;
      }
      pool = Without(pool, taken);
    }
    return pool;
  }

 private:
  // why extraction stops before the next fit, or empty to go on
  std::string StopReason(const std::vector<int>& pool,
                         int rejected_in_a_row) const {
    if (rejected_in_a_row >= options_.max_rejected) {
      return fmt::format("{} fits in a row gave no member (max_rejected)",
                         rejected_in_a_row);
    }
    if (static_cast<int>(result_->cylinders.size()) >= options_.max_cylinders) {
      return fmt::format("max_cylinders ({}) reached", options_.max_cylinders);
    }
    if (pool.size() < static_cast<size_t>(options_.min_cylinder_points)) {
      return fmt::format("{} points left, fewer than min_cylinder_points ({})",
                         pool.size(), options_.min_cylinder_points);
    }
    return "";
  }

  bool Found(const pcl::PointIndices& inliers,
             const pcl::ModelCoefficients& c) const {
    return c.values.size() == 7 &&
           inliers.indices.size() >=
               static_cast<size_t>(options_.min_cylinder_points);
  }

  // Fits each of the pool's Euclidean clusters on its own, largest first,
  // until one holds a cylinder. A member left over is a small share of the
  // pool, so a pair sampled from the whole pool rarely lies on it
  // (scaffold_bay's transoms: 2-6% of 15k points, and no fit of 8000 found
  // them), while in its own cluster most pairs do.
  bool FitInClusters(const std::vector<int>& pool, pcl::PointIndices* inliers,
                     pcl::ModelCoefficients* c) const {
    if (options_.cylinder_cluster_tolerance <= 0) return false;
    pcl::EuclideanClusterExtraction<pcl::PointXYZ> clustering;
    clustering.setClusterTolerance(options_.cylinder_cluster_tolerance);
    clustering.setMinClusterSize(options_.min_cylinder_points);
    clustering.setInputCloud(cloud_);
    clustering.setIndices(pcl::make_shared<pcl::Indices>(pool));
    std::vector<pcl::PointIndices> clusters;  // largest first
    clustering.extract(clusters);
    for (const pcl::PointIndices& cluster : clusters) {
      if (cluster.indices.size() == pool.size()) continue;  // fitted already
      std::vector<int> points(cluster.indices.begin(), cluster.indices.end());
      std::sort(points.begin(), points.end());
      Fit(points, options_.cylinder_final_iterations, inliers, c);
      if (Found(*inliers, *c)) return true;
      if (FitByShape(points, inliers, c)) return true;
    }
    return false;
  }

  // A cylinder from a cluster's shape instead of its normals, for a member
  // seen from one side. The normal-based fit samples two points and meets
  // their normal lines; on a thin member seen over a narrow arc the normals
  // are nearly parallel, their lines meet anywhere along them, and no axis
  // hits the member (tower's far-face beams, 22 mm thick at 4 m: 965 points
  // within 1.5 mm of the true surface over a 100° arc, and no fit of 8000
  // found them). Such an arc does not fix the radius either: circles of 12
  // to 64 mm fit it equally well. So the axis runs along the cluster's
  // principal direction, the radius is the median of the cylinders found so
  // far (a truss has few sizes of member; none found yet, no fit), and the
  // axis's place is the circle of that radius nearest the points, on the
  // side an algebraic circle fit puts the centre.
  bool FitByShape(const std::vector<int>& points, pcl::PointIndices* inliers,
                  pcl::ModelCoefficients* c) const {
    if (!options_.cylinder_shape_fits || result_->cylinders.empty())
      return false;
    std::vector<double> radii;
    for (const CylinderInfo& k : result_->cylinders) radii.push_back(k.radius);
    std::nth_element(radii.begin(), radii.begin() + radii.size() / 2,
                     radii.end());
    const double radius = radii[radii.size() / 2];

    // the points along the cluster's densest line: a cluster often holds
    // the members of a joint
    const std::vector<int> along = AlongLine(points);
    std::vector<Eigen::Vector3d> p;
    for (int i : along)
      p.push_back(cloud_->points[i].getVector3fMap().cast<double>());
    const std::optional<internal::ShapeFit> fit = internal::FitCylinderOfRadius(
        p, radius, options_.cylinder_threshold,
        static_cast<size_t>(options_.min_cylinder_points));
    if (!fit) return false;
    inliers->indices.clear();
    for (size_t k : fit->inliers) inliers->indices.push_back(along[k]);
    const Eigen::Vector3d& o = fit->point;
    const Eigen::Vector3d& u = fit->direction;
    c->values = {float(o.x()), float(o.y()), float(o.z()), float(u.x()),
                 float(u.y()), float(u.z()), float(radius)};
    return true;
  }

  // the points within a member's reach (radius_max + cylinder_threshold)
  // of the RANSAC line (PCL's SACMODEL_LINE) that holds the most of them
  std::vector<int> AlongLine(const std::vector<int>& points) const {
    pcl::PointIndices line;
    pcl::ModelCoefficients coefficients;
    Ransac(pcl::SACMODEL_LINE,
           options_.radius_max + options_.cylinder_threshold,
           options_.cylinder_iterations, false, cloud_, points, &line,
           &coefficients);
    std::vector<int> along(line.indices.begin(), line.indices.end());
    std::sort(along.begin(), along.end());
    return along;
  }

  // one RANSAC cylinder fit over the pool's points (PCL seeds a new sampler
  // in every segment() call, so each fit is reproducible)
  void Fit(const std::vector<int>& pool, int iterations,
           pcl::PointIndices* inliers, pcl::ModelCoefficients* c) const {
    pcl::SACSegmentationFromNormals<pcl::PointXYZ, pcl::Normal> seg;
    seg.setModelType(pcl::SACMODEL_CYLINDER);
    seg.setMethodType(pcl::SAC_RANSAC);
    seg.setDistanceThreshold(options_.cylinder_threshold);
    seg.setNormalDistanceWeight(options_.cylinder_normal_weight);
    seg.setMaxIterations(iterations);
    seg.setRadiusLimits(options_.radius_min, options_.radius_max);
    seg.setOptimizeCoefficients(true);
    seg.setInputCloud(cloud_);
    seg.setInputNormals(normals_);
    seg.setIndices(pcl::make_shared<pcl::Indices>(pool));
    seg.segment(*inliers, *c);
  }

  // The members the fit `c` gives: the runs of its inliers that are long
  // and dense enough, appended to the result with their points, and the
  // cylinder in `info`. Returns the points they take from the pool (their
  // own and the pool's on their surface band), empty when there are none.
  std::vector<int> TakeRuns(const std::vector<int>& pool,
                            const std::vector<int>& inliers,
                            const pcl::ModelCoefficients& c,
                            CylinderInfo* info) {
    const Eigen::Vector3d p0(c.values[0], c.values[1], c.values[2]);
    Eigen::Vector3d u(c.values[3], c.values[4], c.values[5]);
    const double radius = c.values[6];
    // PCL 1.13's optimisation can leave a radius outside the limits or
    // negative (platform-notes): such a fit gives no members
    const bool valid = p0.allFinite() && u.allFinite() && u.norm() > 1e-9 &&
                       std::isfinite(radius) &&
                       radius >= options_.radius_min * 0.999 &&
                       radius <= options_.radius_max * 1.001;
    std::vector<int> taken;
    if (!valid) return taken;
    u.normalize();
    info->point = p0;
    info->direction = u;
    info->radius = radius;
    info->inliers = inliers.size();
    for (Run& run : SplitRuns(*cloud_, inliers, p0, u, options_)) {
      if (static_cast<int>(run.indices.size()) < options_.min_run_points ||
          run.hi - run.lo < options_.min_run_length) {
        continue;
      }
      models::Member m;
      m.id = fmt::format("i{}", result_->members.size());
      m.a = p0 + run.lo * u;
      m.b = p0 + run.hi * u;
      m.radius = radius;
      result_->members.push_back(m);
      taken.insert(taken.end(), run.indices.begin(), run.indices.end());
      const std::vector<int> band =
          OnSurface(*cloud_, pool, m, 2 * options_.cylinder_threshold);
      taken.insert(taken.end(), band.begin(), band.end());
      std::sort(run.indices.begin(), run.indices.end());
      result_->member_points.push_back(std::move(run.indices));
      ++info->runs;
    }
    return taken;
  }

  const PclCloud::Ptr cloud_;
  const Normals::Ptr normals_;
  const InitialOptions& options_;
  InitialResult* const result_;
};

}  // namespace

InitialResult ModelInitial(const PointCloud& input,
                           const InitialOptions& options) {
  options.Validate();
  const auto start = Clock::now();
  InitialResult result;
  result.points_in = input.size();
  if (input.empty()) {
    result.stop_reason = "the cloud is empty";
    return result;
  }
  PclCloud::Ptr cloud = internal::ToPcl(input.points);
  // the working resolution
  if (options.leaf > 0) cloud = internal::VoxelDownsample(*cloud, options.leaf);
  result.points_working = cloud->size();

  // planes out
  auto t0 = Clock::now();
  const std::vector<int> remaining =
      RemovePlanes(cloud, options, &result.planes);
  result.seconds_planes = Seconds(t0);

  // the cloud without planes (TEM crops from it) and its normals
  auto rest = pcl::make_shared<PclCloud>();
  for (int i : remaining) rest->push_back(cloud->points[i]);
  result.points_after_planes = rest->size();
  t0 = Clock::now();
  const Normals::Ptr rest_normals =
      options.smoothing_radius > 0
          ? SmoothWithNormals(options.smoothing_radius, rest.get())
          : EstimateNormals(rest, options.normal_neighbours);
  result.cloud.points = internal::FromPcl(*rest);
  result.seconds_normals = Seconds(t0);
  result.normals.reserve(rest_normals->size());
  for (const pcl::Normal& n : rest_normals->points) {
    result.normals.emplace_back(n.normal_x, n.normal_y, n.normal_z);
  }

  // cylinders one after another; the points of accepted runs leave the pool
  t0 = Clock::now();
  const std::vector<int> pool =
      CylinderExtraction(rest, rest_normals, options, &result).Extract();
  result.seconds_cylinders = Seconds(t0);
  result.points_unexplained = pool.size();
  result.seconds_total = Seconds(start);
  return result;
}

}  // namespace climb::tem
