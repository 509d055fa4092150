// The statistical outlier removal against PCL's own filter, and its grid
// neighbour search against an exhaustive one.

#include "outliers.h"

#include <gtest/gtest.h>
#include <pcl/filters/statistical_outlier_removal.h>

#include <cmath>
#include <limits>
#include <random>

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
    std::vector<Eigen::Vector3f> points;
    for (const pcl::PointXYZ& p : *cloud) points.push_back(p.getVector3fMap());
    const std::vector<Eigen::Vector3f> kept =
        internal::RemoveStatisticalOutliers(points, k, 2.0, 0.005);
    ASSERT_EQ(kept.size(), expected.size()) << "k = " << k;
    // some strays go, the surface stays
    EXPECT_LT(kept.size(), cloud->size());
    EXPECT_GT(kept.size(), 40000u - 400u);
    for (size_t i = 0; i < kept.size(); ++i) {
      ASSERT_EQ(kept[i], expected[i].getVector3fMap())
          << "point " << i << ", k = " << k;
    }
  }
}

// PCL's mean neighbour distance by exhaustive search: every float squared
// distance (FLANN's L2_Simple: differences squared and summed in order),
// the k + 1 smallest ascending, the roots of all but the first summed in
// double (0 for a non-finite point; over the others when there are fewer)
std::vector<float> Exhaustive(const std::vector<Eigen::Vector3f>& points,
                              int k) {
  std::vector<float> out(points.size(), 0.0f);
  for (size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite()) continue;
    std::vector<float> squared;
    for (const Eigen::Vector3f& p : points) {
      if (!p.allFinite()) continue;
      float sum = 0.0f;
      for (int a = 0; a < 3; ++a) {
        const float d = points[i][a] - p[a];
        sum += d * d;
      }
      squared.push_back(sum);
    }
    std::sort(squared.begin(), squared.end());
    const size_t need = std::min(squared.size(), static_cast<size_t>(k) + 1);
    double sum = 0.0;
    for (size_t j = 1; j < need; ++j) sum += std::sqrt(squared[j]);
    out[i] = need > 1 ? static_cast<float>(sum / (need - 1)) : 0.0f;
  }
  return out;
}

// Points that probe the grid's edge cases: a dense patch (neighbours within
// the 3x3x3 cells), strays far from everything (shells searched outwards),
// points exactly on cell borders of the 5 mm cells used below, duplicates
// (ties at distance 0) and a non-finite point, which is neither searched
// nor anyone's neighbour.
std::vector<Eigen::Vector3f> AwkwardPoints() {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> patch(0.0f, 0.05f), far(-2.0f, 2.0f);
  std::vector<Eigen::Vector3f> points;
  for (int i = 0; i < 400; ++i)
    points.emplace_back(patch(rng), patch(rng), 0.001f * patch(rng));
  for (int i = 0; i < 40; ++i)
    points.emplace_back(far(rng), far(rng), far(rng));
  for (int i = 0; i < 10; ++i)
    for (int j = 0; j < 10; ++j)
      points.emplace_back(0.005f * i, 0.005f * j, 0.1f);
  for (int i = 0; i < 5; ++i) points.push_back(points[i]);
  points.emplace_back(std::numeric_limits<float>::quiet_NaN(), 0.0f, 0.0f);
  return points;
}

TEST(NeighbourDistances, EqualAnExhaustiveSearchForAnyCellAndThreads) {
  const std::vector<Eigen::Vector3f> points = AwkwardPoints();
  for (const int k : {1, 8, 20}) {
    const std::vector<float> expected = Exhaustive(points, k);
    // cells from far below to far above the neighbours' distances: only
    // the speed may change
    for (const double cell : {0.0005, 0.005, 0.02, 3.0}) {
      for (const int threads : {1, 3}) {
        size_t valid = 0;
        const std::vector<float> got =
            internal::MeanNeighbourDistances(points, k, cell, threads, &valid);
        EXPECT_EQ(valid, points.size() - 1);
        ASSERT_EQ(got.size(), expected.size());
        for (size_t i = 0; i < got.size(); ++i) {
          // bit for bit: the outlier threshold is compared with these
          ASSERT_EQ(got[i], expected[i])
              << "point " << i << ", k = " << k << ", cell = " << cell;
        }
      }
    }
  }
}

TEST(NeighbourDistances, FewerPointsThanNeighboursAveragesTheOthers) {
  const std::vector<Eigen::Vector3f> points = {{0, 0, 0}, {1, 0, 0}, {0, 2, 0}};
  size_t valid = 0;
  const std::vector<float> got =
      internal::MeanNeighbourDistances(points, 20, 0.01, 1, &valid);
  EXPECT_EQ(valid, 3u);
  // point 0's two neighbours lie 1 and 2 m away
  EXPECT_FLOAT_EQ(got[0], 1.5f);
  EXPECT_FLOAT_EQ(got[1], static_cast<float>((1 + std::sqrt(5.0)) / 2));
  size_t none = 1;
  EXPECT_TRUE(internal::MeanNeighbourDistances({}, 20, 0.01, 2, &none).empty());
  EXPECT_EQ(none, 0u);
}

}  // namespace
}  // namespace climb::tem
