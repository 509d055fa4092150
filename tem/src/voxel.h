#pragma once
// Voxel-grid downsampling that works on clouds of any extent (private).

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

}  // namespace climb::tem::internal
