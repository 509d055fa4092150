#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

#include "tem/point_cloud.h"

namespace climb::tem {
namespace {

namespace fs = std::filesystem;

fs::path TempDir() {
  const fs::path d =
      fs::temp_directory_path() /
      ("climb_cloud_io_" +
       std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "_" +
       ::testing::UnitTest::GetInstance()->current_test_info()->name());
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string ErrorOf(const fs::path& p) {
  try {
    ReadCloud(p);
  } catch (const CloudError& e) {
    return e.what();
  }
  return "";
}

PointCloud Some(size_t n) {
  PointCloud c;
  for (size_t i = 0; i < n; ++i)
    c.points.emplace_back(0.001f * i, -0.5f * i, 3.25f + i);
  return c;
}

TEST(CloudIo, PcdAndPlyRoundTripExactly) {
  const fs::path d = TempDir();
  const PointCloud c = Some(1000);
  for (const char* name : {"c.pcd", "c.ply"}) {
    WriteCloud(c, d / name);
    CloudReadInfo info;
    const PointCloud back = ReadCloud(d / name, &info);
    ASSERT_EQ(back.size(), c.size()) << name;
    EXPECT_EQ(info.points_in_file, c.size());
    for (size_t i = 0; i < c.size(); ++i)
      EXPECT_EQ(back.points[i], c.points[i]);
  }
  // no temporary file is left behind
  size_t files = 0;
  for (const auto& e : fs::directory_iterator(d)) files += e.is_regular_file();
  EXPECT_EQ(files, 2u);
}

TEST(CloudIo, EmptyCloudRoundTrips) {
  const fs::path d = TempDir();
  WriteCloud(PointCloud{}, d / "e.pcd");
  EXPECT_TRUE(ReadCloud(d / "e.pcd").empty());
  WriteCloud(PointCloud{}, d / "e.ply");
  EXPECT_TRUE(ReadCloud(d / "e.ply").empty());
}

TEST(CloudIo, NanPointsAreDroppedAndCounted) {
  const fs::path d = TempDir();
  std::ofstream(d / "nan.pcd")
      << "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
         "WIDTH 3\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 3\nDATA ascii\n"
         "1 2 3\nnan nan nan\n4 5 6\n";
  CloudReadInfo info;
  const PointCloud c = ReadCloud(d / "nan.pcd", &info);
  EXPECT_EQ(c.size(), 2u);
  EXPECT_EQ(info.dropped_nonfinite, 1u);
  EXPECT_EQ(c.points[1], Eigen::Vector3f(4, 5, 6));
}

TEST(CloudIo, BadFilesGiveClearErrors) {
  const fs::path d = TempDir();
  // truncated binary PCD: the header announces 1000 points, half are there
  WriteCloud(Some(1000), d / "full.pcd");
  const auto size = fs::file_size(d / "full.pcd");
  fs::copy_file(d / "full.pcd", d / "cut.pcd");
  fs::resize_file(d / "cut.pcd", size - 6000);
  const std::string cut = ErrorOf(d / "cut.pcd");
  EXPECT_NE(cut.find("cut.pcd"), std::string::npos) << cut;
  EXPECT_NE(cut.find("truncated"), std::string::npos) << cut;
  EXPECT_NE(cut.find("1000 points"), std::string::npos) << cut;

  std::ofstream(d / "text.pcd") << "hello\n";
  EXPECT_NE(ErrorOf(d / "text.pcd").find("text.pcd: not a PCD file"),
            std::string::npos)
      << ErrorOf(d / "text.pcd");
  std::ofstream(d / "empty.ply");
  EXPECT_NE(ErrorOf(d / "empty.ply").find("empty.ply: the file is empty"),
            std::string::npos);
  EXPECT_NE(ErrorOf(d / "none.pcd").find("none.pcd: no such file"),
            std::string::npos);
  EXPECT_NE(ErrorOf(d / "c.xyz").find("expected .pcd or .ply"),
            std::string::npos);
  std::ofstream(d / "cut.ply") << "ply\nformat binary_little_endian 1.0\n"
                                  "element vertex 100\nproperty float x\n"
                                  "property float y\nproperty float z\n"
                                  "end_header\n1234";
  EXPECT_NE(
      ErrorOf(d / "cut.ply").find("cut.ply: the PLY file could not be read"),
      std::string::npos)
      << ErrorOf(d / "cut.ply");
}

}  // namespace
}  // namespace climb::tem
