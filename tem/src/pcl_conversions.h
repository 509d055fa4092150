#pragma once
// Conversions between tem::PointCloud and PCL clouds (private to tem).

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "tem/point_cloud.h"

namespace climb::tem::internal {

inline pcl::PointCloud<pcl::PointXYZ>::Ptr ToPcl(
    const std::vector<Eigen::Vector3f>& points) {
  auto out = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  out->points.resize(points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    out->points[i].getVector3fMap() = points[i];
  }
  out->width = static_cast<std::uint32_t>(points.size());
  out->height = 1;
  out->is_dense = true;
  return out;
}

inline std::vector<Eigen::Vector3f> FromPcl(
    const pcl::PointCloud<pcl::PointXYZ>& cloud) {
  std::vector<Eigen::Vector3f> out;
  out.reserve(cloud.size());
  for (const pcl::PointXYZ& p : cloud.points) {
    out.push_back(p.getVector3fMap());
  }
  return out;
}

}  // namespace climb::tem::internal
