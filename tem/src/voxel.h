#pragma once
// Voxel-grid downsampling that works on clouds of any extent, and
// statistical outlier removal on every core (private).

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

namespace climb::tem::internal {

/// pcl::VoxelGrid (the centroid of the points in each leaf³ cell), split
/// into slabs along x when the cloud's extent would overflow VoxelGrid's
/// 32-bit cell index (PCL then returns its input unfiltered with a
/// warning). Slab borders lie on cell borders, so the result equals one
/// global grid's.
pcl::PointCloud<pcl::PointXYZ>::Ptr VoxelDownsample(
    const pcl::PointCloud<pcl::PointXYZ>& cloud, double leaf);

/// pcl::StatisticalOutlierRemoval (mean distance to the k nearest
/// neighbours, kept below μ + stddev_mul·σ over the cloud) with the
/// neighbour searches spread over the machine's cores: PCL 1.13's runs on
/// one. The same kd-tree, sums and threshold, so the same points are kept,
/// in their order.
pcl::PointCloud<pcl::PointXYZ>::Ptr RemoveStatisticalOutliers(
    const pcl::PointCloud<pcl::PointXYZ>::Ptr& cloud, int k, double stddev_mul);

}  // namespace climb::tem::internal
