#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>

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
  EXPECT_NE(ErrorOf(d / "text.pcd").find("text.pcd: line 1: not a PCD file"),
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
  const std::string cut_ply = ErrorOf(d / "cut.ply");
  EXPECT_NE(cut_ply.find("cut.ply: line 7: the data is truncated"),
            std::string::npos)
      << cut_ply;
  EXPECT_NE(cut_ply.find("100 vertex rows"), std::string::npos) << cut_ply;
}

// point i of the fixtures' known cloud, metres, exactly as
// tests/tem/data/make_open3d_clouds.py computes it: whole millimetres
Eigen::Vector3d KnownPoint(int i) {
  const long long k = i;
  return Eigen::Vector3d(37 * k - 4001, (13 * k * k) % 20011 - 10005,
                         97 * k + 1) /
         1000.0;
}
constexpr int kKnownPoints = 200;

// the text of a file's header (up to PLY's end_header or PCD's DATA line)
std::string HeaderOf(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::string header, line;
  while (std::getline(in, line)) {
    header += line + "\n";
    if (line.rfind("end_header", 0) == 0 || line.rfind("DATA", 0) == 0) break;
  }
  return header;
}

TEST(CloudIo, FixturesCoordinatesAreMostlyNotFloats) {
  // the known cloud must tell float from double: a coordinate that is exact
  // as float would read the same through a reader that mixed them up
  int exact = 0;
  for (int i = 0; i < kKnownPoints; ++i) {
    for (int a = 0; a < 3; ++a) {
      const double v = KnownPoint(i)[a];
      exact += static_cast<double>(static_cast<float>(v)) == v;
    }
  }
  EXPECT_LT(exact, 3 * kKnownPoints / 100);  // multiples of 1/8 m only
}

// files written by Open3D 0.16 and by PCL 1.13's converters
// (tests/tem/data/make_open3d_clouds.py), in every encoding and precision
struct Fixture {
  const char* file;
  bool is_double;  // what the header must declare, or the test tests less
};

constexpr Fixture kFixtures[] = {
    {"open3d_double_ascii.ply", true},
    {"open3d_double_binary.ply", true},
    {"open3d_float_ascii.ply", false},
    {"open3d_float_binary.ply", false},
    {"open3d_double_ascii.pcd", true},
    {"open3d_double_binary.pcd", true},
    {"open3d_double_binary_compressed.pcd", true},
    {"open3d_float_ascii.pcd", false},
    {"open3d_float_binary.pcd", false},
    {"open3d_float_binary_compressed.pcd", false},
    {"open3d_double_normals_colours_binary.ply", true},
    {"open3d_float_normals_colours_binary_compressed.pcd", false},
    {"pcl_double_ascii.ply", true},
    {"pcl_double_binary_little_endian.ply", true},
    {"pcl_double_binary_big_endian.ply", true},
    {"pcl_double_binary.pcd", true},
    {"pcl_double_binary_compressed.pcd", true},
    {"pcl_float_ascii.ply", false},
    {"pcl_float_binary_little_endian.ply", false},
    {"pcl_float_binary_big_endian.ply", false},
    {"pcl_float_binary.pcd", false},
    {"pcl_float_binary_compressed.pcd", false},
};

TEST(CloudIo, ReadsOpen3dAndPclFilesInEveryEncodingAndPrecision) {
  const fs::path dir = fs::path(CLIMB_SOURCE_DIR) / "tests/tem/data/clouds";
  for (const Fixture& f : kFixtures) {
    SCOPED_TRACE(f.file);
    const std::string header = HeaderOf(dir / f.file);
    const bool declares_double =
        header.find("property double x") != std::string::npos ||
        header.find("SIZE 8 8 8") != std::string::npos;
    EXPECT_EQ(declares_double, f.is_double) << header;
    CloudReadInfo info;
    const PointCloud c = ReadCloud(dir / f.file, &info);
    ASSERT_EQ(c.size(), kKnownPoints);
    EXPECT_EQ(info.points_in_file, kKnownPoints);
    EXPECT_EQ(info.dropped_nonfinite, 0u);
    EXPECT_TRUE(info.warnings.empty());
    // exact: each file holds the float nearest the known value, the double
    // (rounded to float by the reader), or a decimal that reads back as
    // that float. Open3D prints 6 (PLY) or 10 (PCD) significant digits, PCL
    // 8, and whole millimetres below 100 m need at most 5. (8 digits do not
    // bring every float back, but they spell these.)
    for (int i = 0; i < kKnownPoints; ++i) {
      ASSERT_EQ(c.points[i], KnownPoint(i).cast<float>()) << "point " << i;
    }
  }
}

TEST(CloudIo, ReadsCoordinatesAtAnyOffsetAndOfMixedPrecision) {
  // x, y, z after another field, out of order, double and float mixed
  const fs::path d = TempDir();
  std::ofstream(d / "mixed.pcd")
      << "VERSION 0.7\nFIELDS intensity z y x\nSIZE 1 8 4 8\nTYPE U F F F\n"
         "COUNT 1 1 1 1\nWIDTH 2\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\n"
         "POINTS 2\nDATA ascii\n"
         "200 0.3 0.2 0.1\n7 -3.25 1e-3 12.345\n";
  const PointCloud c = ReadCloud(d / "mixed.pcd");
  ASSERT_EQ(c.size(), 2u);
  // each is the float nearest the decimal (strtof and a double rounded to
  // float agree here), so equality is exact
  EXPECT_EQ(c.points[0], Eigen::Vector3f(0.1f, 0.2f, 0.3f));
  EXPECT_EQ(c.points[1], Eigen::Vector3f(12.345f, 1e-3f, -3.25f));
}

TEST(CloudIo, FileWithoutCoordinatesNamesTheFieldsItHas) {
  const fs::path d = TempDir();
  std::ofstream(d / "normals.ply")
      << "ply\nformat ascii 1.0\nelement vertex 2\nproperty float nx\n"
         "property float ny\nproperty float nz\nproperty uchar red\n"
         "property uchar green\nproperty uchar blue\nend_header\n"
         "0 0 1 255 0 0\n0 1 0 0 255 0\n";
  // PCL names the normals normal_x... and packs the colours into rgb
  EXPECT_EQ(ErrorOf(d / "normals.ply"),
            (d / "normals.ply").string() +
                ": no x, y, z fields; it has: normal_x normal_y normal_z rgb");
  std::ofstream(d / "flat.pcd")
      << "VERSION 0.7\nFIELDS x y intensity\nSIZE 4 4 4\nTYPE F F F\n"
         "COUNT 1 1 1\nWIDTH 1\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\n"
         "POINTS 1\nDATA ascii\n1 2 3\n";
  EXPECT_EQ(ErrorOf(d / "flat.pcd"),
            (d / "flat.pcd").string() + ": no z field; it has: x y intensity");
  // a mesh without vertices has no fields at all
  std::ofstream(d / "faces.ply")
      << "ply\nformat ascii 1.0\nelement face 0\n"
         "property list uchar int vertex_indices\nend_header\n";
  EXPECT_EQ(
      ErrorOf(d / "faces.ply"),
      (d / "faces.ply").string() + ": no x, y, z fields; it has no fields");
}

// a PCD header with these FIELDS, SIZE, TYPE and COUNT lines and one point
std::string PcdWith(const char* fields, const char* size, const char* type,
                    const char* count, const char* point) {
  std::ostringstream s;
  s << "VERSION 0.7\nFIELDS " << fields << "\nSIZE " << size << "\nTYPE "
    << type << "\nCOUNT " << count
    << "\nWIDTH 1\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 1\nDATA ascii\n"
    << point << "\n";
  return s.str();
}

TEST(CloudIo, CoordinatesOfOtherTypesAreRefusedNamingTheType) {
  const fs::path d = TempDir();
  std::ofstream(d / "uchar.ply")
      << "ply\nformat ascii 1.0\nelement vertex 1\nproperty uchar x\n"
         "property float y\nproperty float z\nend_header\n3 1.5 2.5\n";
  EXPECT_EQ(ErrorOf(d / "uchar.ply"),
            (d / "uchar.ply").string() +
                ": field x is uchar; a coordinate must be float or double");
  std::ofstream(d / "int.ply")
      << "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"
         "property int y\nproperty float z\nend_header\n3 1 2.5\n";
  EXPECT_EQ(ErrorOf(d / "int.ply"),
            (d / "int.ply").string() +
                ": field y is int; a coordinate must be float or double");
  std::ofstream(d / "u8.pcd")
      << PcdWith("x y z", "4 4 1", "F F U", "1 1 1", "1 2 3");
  EXPECT_EQ(ErrorOf(d / "u8.pcd"),
            (d / "u8.pcd").string() +
                ": field z is TYPE U SIZE 1; a coordinate must be TYPE F "
                "SIZE 4 or 8");
  std::ofstream(d / "count.pcd")
      << PcdWith("x y z", "4 4 4", "F F F", "3 1 1", "1 2 3 4 5");
  EXPECT_EQ(ErrorOf(d / "count.pcd"),
            (d / "count.pcd").string() +
                ": field x has 3 values per point; a coordinate has 1");
}

// an ASCII PCD of double x, y, z with these point lines
std::string DoublePcd(const std::vector<std::string>& points) {
  std::ostringstream s;
  s << "VERSION 0.7\nFIELDS x y z\nSIZE 8 8 8\nTYPE F F F\nCOUNT 1 1 1\n"
    << "WIDTH " << points.size() << "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\n"
    << "POINTS " << points.size() << "\nDATA ascii\n";
  for (const std::string& p : points) s << p << "\n";
  return s.str();
}

TEST(CloudIo, MostlyNonFiniteCloudGivesAWarningWithTheCount) {
  const fs::path d = TempDir();
  // 7 of 10 dropped: NaN in any one coordinate, or a double beyond float's
  // range (it would be infinite in metres as float)
  std::ofstream(d / "mostly_nan.pcd")
      << DoublePcd({"1 2 3", "nan 2 3", "1 nan 3", "1 2 nan", "nan nan nan",
                    "4 5 6", "1e300 0 0", "0 -1e300 0", "nan 0 0", "7 8 9"});
  CloudReadInfo info;
  const PointCloud c = ReadCloud(d / "mostly_nan.pcd", &info);
  ASSERT_EQ(c.size(), 3u);
  EXPECT_EQ(c.points[2], Eigen::Vector3f(7, 8, 9));
  EXPECT_EQ(info.points_in_file, 10u);
  EXPECT_EQ(info.dropped_nonfinite, 7u);
  ASSERT_EQ(info.warnings.size(), 1u);
  EXPECT_EQ(info.warnings[0],
            (d / "mostly_nan.pcd").string() +
                ": 7 of 10 points are not finite and were dropped");
  // exactly half is not more than half: counted, no warning
  std::ofstream(d / "half.pcd")
      << DoublePcd({"1 2 3", "nan 2 3", "4 5 6", "nan nan nan"});
  ReadCloud(d / "half.pcd", &info);
  EXPECT_EQ(info.dropped_nonfinite, 2u);
  EXPECT_TRUE(info.warnings.empty());
}

}  // namespace
}  // namespace climb::tem
