// The parallel statistical outlier removal against PCL's own filter.

#include <gtest/gtest.h>
#include <pcl/filters/statistical_outlier_removal.h>

#include <random>

#include "voxel.h"

namespace climb::tem {
namespace {

using Cloud = pcl::PointCloud<pcl::PointXYZ>;

// A 1 m square of points 5 mm apart (a voxelised surface) with 1 mm of
// noise, and 300 stray points within 10 cm of it: the strays lie far from
// their neighbours, so some are removed, and the surface's edge points lie
// near the threshold, which makes a tie-break or rounding difference show.
Cloud::Ptr SurfaceWithStrays() {
  std::mt19937 rng(5);
  std::normal_distribution<float> noise(0.0f, 0.001f);
  std::uniform_real_distribution<float> box(-0.1f, 1.1f);
  auto cloud = pcl::make_shared<Cloud>();
  for (int i = 0; i < 200; ++i)
    for (int j = 0; j < 200; ++j)
      cloud->push_back({i * 0.005f, j * 0.005f, noise(rng)});
  for (int i = 0; i < 300; ++i)
    cloud->push_back({box(rng), box(rng), 0.1f * box(rng)});
  return cloud;
}

TEST(StatisticalOutliers, KeepsThePointsPclKeepsInTheirOrder) {
  const Cloud::Ptr cloud = SurfaceWithStrays();
  for (const int k : {8, 20}) {
    pcl::StatisticalOutlierRemoval<pcl::PointXYZ> sor;
    sor.setMeanK(k);
    sor.setStddevMulThresh(2.0);
    sor.setInputCloud(cloud);
    Cloud expected;
    sor.filter(expected);
    const Cloud::Ptr kept = internal::RemoveStatisticalOutliers(cloud, k, 2.0);
    ASSERT_EQ(kept->size(), expected.size()) << "k = " << k;
    // some strays go, the surface stays
    EXPECT_LT(kept->size(), cloud->size());
    EXPECT_GT(kept->size(), 40000u - 400u);
    for (size_t i = 0; i < kept->size(); ++i) {
      ASSERT_EQ((*kept)[i].getVector3fMap(), expected[i].getVector3fMap())
          << "point " << i << ", k = " << k;
    }
  }
}

}  // namespace
}  // namespace climb::tem
