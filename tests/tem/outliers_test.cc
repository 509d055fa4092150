// The statistical outlier removal against PCL's own filter, and its grid
// neighbour search against an exhaustive one.

#include "outliers.h"

#include <gtest/gtest.h>
#include <pcl/filters/statistical_outlier_removal.h>

#include <algorithm>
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

TEST(RelativeSpacing, FollowsTheRangeAndTheFramesThatSawAPoint) {
  const models::CameraIntrinsics K;  // fx = fy = 365 px, 512 x 424
  const double leaf = 0.005;
  const std::vector<Eigen::Isometry3d> one = {Eigen::Isometry3d::Identity()};
  // on the optical axis at z, one frame samples every z / 365 m: relative
  // to 5 mm that is z / 1.825; nearer than 1.825 m the leaf is the spacing
  // then: in front, out of the image (u = 1168 px), beyond max_range and
  // behind the camera
  const std::vector<Eigen::Vector3f> points = {
      {0, 0, 2}, {0, 0, 4}, {0, 0, 1}, {5, 0, 2}, {0, 0, 5}, {0, 0, -2}};
  const std::vector<float> r =
      internal::RelativeSpacing(points, K, one, leaf, 0.5, 4.5);
  ASSERT_EQ(r.size(), points.size());
  // float projections: a relative error of 1e-6
  EXPECT_NEAR(r[0], 2 / 1.825, 1e-5);
  EXPECT_NEAR(r[1], 4 / 1.825, 1e-5);
  EXPECT_EQ(r[2], 1.0f);
  EXPECT_EQ(r[3], 1.0f);
  EXPECT_EQ(r[4], 1.0f);
  EXPECT_EQ(r[5], 1.0f);
  // two frames at the same place sample twice as densely: 1/sqrt(2)
  const std::vector<Eigen::Isometry3d> two(2, Eigen::Isometry3d::Identity());
  EXPECT_NEAR(internal::RelativeSpacing({{0, 0, 4}}, K, two, leaf, 0.5, 4.5)[0],
              4 / 1.825 / std::sqrt(2.0), 1e-5);
}

TEST(StatisticalOutliers, ASparseSurfaceIsJudgedAtItsOwnSpacing) {
  // SurfaceWithStrays (40,000 points 5 mm apart, 300 strays) and a patch 2 m
  // away sampled every 15 mm, as one frame samples a surface 5.5 m away:
  // its mean neighbour distance is three times the surface's, far above
  // the cloud's threshold, so the plain filter removes it
  const Cloud::Ptr cloud = SurfaceWithStrays();
  std::vector<Eigen::Vector3f> points;
  for (const pcl::PointXYZ& p : *cloud) points.push_back(p.getVector3fMap());
  const size_t patch_begin = points.size();
  for (int i = 0; i < 30; ++i)
    for (int j = 0; j < 30; ++j)
      points.emplace_back(i * 0.015f, j * 0.015f, 2.0f);
  const std::vector<Eigen::Vector3f> plain =
      internal::RemoveStatisticalOutliers(points, 20, 2.0, 0.005);
  const auto in_patch = [](const Eigen::Vector3f& p) { return p.z() > 1.5f; };
  EXPECT_EQ(std::count_if(plain.begin(), plain.end(), in_patch), 0);
  // judged at its own spacing (relative 3) the patch stays; every other
  // point (relative 1) is kept or removed as before, the strays too
  std::vector<float> relative(points.size(), 1.0f);
  std::fill(relative.begin() + patch_begin, relative.end(), 3.0f);
  const std::vector<Eigen::Vector3f> aware =
      internal::RemoveStatisticalOutliers(points, 20, 2.0, 0.005, &relative);
  ASSERT_EQ(aware.size(), plain.size() + 900);
  for (size_t i = 0; i < plain.size(); ++i) ASSERT_EQ(aware[i], plain[i]);
  EXPECT_EQ(std::count_if(aware.begin(), aware.end(), in_patch), 900);
}

}  // namespace
}  // namespace climb::tem
