#pragma once
// Statistical outlier removal on every core, with exact k-nearest-neighbour
// searches in a uniform grid (private to tem).

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "models/camera.h"

namespace climb::tem::internal {

/// For each point of `points`, the mean distance to its k nearest other
/// points, computed as pcl::StatisticalOutlierRemoval does it with PCL's
/// kd-tree: float squared distances, the k+1 nearest (the point itself
/// first) in ascending order, the square roots of all but the first summed
/// in double and divided by k. So the values are PCL's bit for bit, ties
/// included (tied neighbours are at equal distances).
///
/// The points are sorted into cubic cells of side `cell` (m); each point's
/// neighbours are searched in the 3×3×3 cells around its own, and in
/// growing shells of cells when its k-th neighbour could lie beyond the
/// block's faces (every point at once when a shell would hold more cells
/// than the grid). Any positive `cell` gives the same values; it is fastest
/// when most k-th neighbours lie within one cell (for a surface sampled
/// every s, about s·sqrt((k+1)/π)). A kd-tree descends for every query;
/// here the cells around a cell are gathered once for all of its points,
/// from a hash table that keeps a row of cells in neighbouring slots. On
/// exp2's voxel-fused map (1.25M points, k = 20) that took 1.1 s on two
/// cores, where PCL's kd-tree searches spread over them took 3.1 s.
///
/// A non-finite point is not searched and not a neighbour: its value is 0
/// and it is not counted in `*valid` (the number of points with a value).
/// When fewer than k+1 points are finite, each mean is over the others.
/// The searches run on `threads` threads; the values do not depend on it.
std::vector<float> MeanNeighbourDistances(
    const std::vector<Eigen::Vector3f>& points, int k, double cell, int threads,
    size_t* valid);

/// pcl::StatisticalOutlierRemoval: the points whose mean distance to their
/// k nearest neighbours is not above μ + stddev_mul·σ over the cloud (PCL's
/// statistics, term for term), in their order. The same points as PCL's
/// filter keeps, from the searches above on every core (PCL 1.13's run on
/// one). `spacing` (m) is the cloud's sampling distance (a fused map's
/// voxel size), which sets the grid's cells for speed only.
///
/// With `relative_spacing` (one value ≥ 1 per point, RelativeSpacing), the
/// threshold stays the cloud's, but each point's mean distance is divided
/// by its value before the test: a surface the cameras sampled sparser
/// than the cloud's spacing (far, and seen by few frames) is judged
/// against the spacing it was sampled at. Points at value 1 are kept or
/// removed exactly as without it.
std::vector<Eigen::Vector3f> RemoveStatisticalOutliers(
    const std::vector<Eigen::Vector3f>& points, int k, double stddev_mul,
    double spacing, const std::vector<float>* relative_spacing = nullptr);

/// The spacing each point's surface was sampled at, relative to `leaf`
/// (the fused map's voxel size): max(1, 1 / (leaf · sqrt(ρ))), where ρ =
/// Σ fx·fy / z_j² over the frames j (camera poses X_WO) whose image the
/// point projects into at a depth z_j within [min_range, max_range]: each
/// such frame sampled a surface facing it every z_j/fx by z_j/fy. The
/// frames that had the point hidden, and a slanted surface, make the true
/// spacing larger, not smaller, so the estimate errs towards 1 (the plain
/// filter). A point no frame sees gets 1.
std::vector<float> RelativeSpacing(const std::vector<Eigen::Vector3f>& points,
                                   const models::CameraIntrinsics& K,
                                   const std::vector<Eigen::Isometry3d>& X_WO,
                                   double leaf, double min_range,
                                   double max_range);

}  // namespace climb::tem::internal
