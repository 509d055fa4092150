#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>

#include "tem/point_cloud.h"

namespace climb::tem {
namespace {

namespace fs = std::filesystem;

// the folder of this test binary's files, removed when its tests end
fs::path Root() {
  static const fs::path root = fs::temp_directory_path() /
                               ("climb_cloud_io_" + std::to_string(::getpid()));
  return root;
}

class RemoveRoot : public ::testing::Environment {
 public:
  void TearDown() override { fs::remove_all(Root()); }
};
[[maybe_unused]] ::testing::Environment* const kRemoveRoot =
    ::testing::AddGlobalTestEnvironment(new RemoveRoot);

// a fresh folder for the current test
fs::path TempDir() {
  const fs::path d =
      Root() / ::testing::UnitTest::GetInstance()->current_test_info()->name();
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

// ------------------------------------------------------ header checks ----
// The header checks that ReadCloud makes before PCL reads a file
// (tem/src/cloud_header.h): each hostile header is refused with a message
// naming the file, the line and what is allowed, and the inputs with which
// pcd_fuzz and ply_fuzz crashed PCL give such an error instead of a crash.

// the message of the CloudError that reading `bytes` as file `name` gives,
// the file's path taken off its front; "" when it is read
std::string ErrorOfBytes(const std::string& name, const std::string& bytes) {
  const fs::path p = TempDir() / name;
  std::ofstream(p, std::ios::binary) << bytes;
  try {
    ReadCloud(p);
  } catch (const CloudError& e) {
    const std::string what = e.what();
    const std::string prefix = p.string() + ": ";
    EXPECT_EQ(what.rfind(prefix, 0), 0u) << what;
    return what.substr(std::min(what.size(), prefix.size()));
  }
  return "";
}

constexpr const char* kPcdStart =
    "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n";

TEST(CloudHeader, PcdKeywordsMustComeInOrderWithTheirValues) {
  EXPECT_EQ(ErrorOfBytes("a.pcd", "DATA\n"),
            "line 1: no FIELDS line before DATA");
  EXPECT_EQ(
      ErrorOfBytes("a.pcd", "FIELDS x y z\nPOINTS 4294672950\nDATA ascii\n"),
      "line 2: no SIZE line before POINTS");
  EXPECT_EQ(ErrorOfBytes("a.pcd", std::string(kPcdStart) + "WIDTH -5\n"),
            "line 6: WIDTH '-5' is not a count (decimal digits, at most "
            "4294967295)");
  EXPECT_EQ(ErrorOfBytes("a.pcd", "FIELDS x y z\nSIZE 4 4\n"),
            "line 2: SIZE has 2 values for 3 FIELDS");
  EXPECT_EQ(ErrorOfBytes("a.pcd", "FIELDS x y z\nSIZE 4 4 3\n"),
            "line 2: SIZE 3 is not 1, 2, 4 or 8");
  EXPECT_EQ(ErrorOfBytes("a.pcd", "FIELDS x y z\nSIZE 4 4 2\nTYPE F F F\n"),
            "line 3: TYPE F of SIZE 2: F is 4 or 8 bytes");
  EXPECT_EQ(
      ErrorOfBytes("a.pcd", std::string(kPcdStart) + "WIDTH 1\nCOUNT 1 1 1\n"),
      "line 7: COUNT comes after WIDTH or twice; the order is VERSION, "
      "FIELDS, SIZE, TYPE, COUNT, WIDTH, HEIGHT, VIEWPOINT, POINTS, "
      "DATA");
  EXPECT_EQ(
      ErrorOfBytes("a.pcd", std::string(kPcdStart) +
                                "WIDTH 2\nHEIGHT 3\nPOINTS 5\nDATA ascii\n"),
      "line 9: POINTS 5 is not WIDTH 2 × HEIGHT 3");
  EXPECT_EQ(ErrorOfBytes("a.pcd", std::string(kPcdStart) +
                                      "WIDTH 1\nPOINTS 1\nDATA binary_lzf\n"),
            "line 8: DATA 'binary_lzf' is not ascii, binary or "
            "binary_compressed");
  // PCL reads header lines on after DATA while they begin with a keyword
  EXPECT_EQ(ErrorOfBytes("a.pcd", std::string(kPcdStart) +
                                      "WIDTH 1\nPOINTS 1\nDATA binary\n\n# a\n"
                                      "POINTS 99999999\n"),
            "line 11: the data after DATA begins with 'POINTS 99999999', "
            "which PCL would read as a header line");
  // PCL matches keywords by their first letters: this was VIEWPOINT to it
  EXPECT_EQ(ErrorOfBytes("a.pcd", std::string(kPcdStart) + "VIEWPOINTS 0\n"),
            "line 6: not a PCD file: 'VIEWPOINTS 0' is not a header line "
            "(VERSION, FIELDS, SIZE, TYPE, COUNT, WIDTH, HEIGHT, VIEWPOINT, "
            "POINTS, DATA or a # comment)");
}

TEST(CloudHeader, PcdCountsAreBoundedByTheBytesOfData) {
  const std::string head = std::string(kPcdStart) +
                           "WIDTH 1000000000\nHEIGHT 1\nPOINTS 1000000000\n";
  // 12 GB of binary points in a file of a few bytes
  EXPECT_EQ(ErrorOfBytes("a.pcd", head + "DATA binary\n0123"),
            "line 9: the data is truncated or corrupt: the header announces "
            "1000000000 points of 12 bytes; the file holds 4 bytes of data");
  // 3·10^9 values need 6·10^9 characters at least
  EXPECT_EQ(ErrorOfBytes("a.pcd", head + "DATA ascii\n1 2 3\n"),
            "line 9: the data is truncated or corrupt: the header announces "
            "1000000000 points of 12 bytes; the file holds 6 bytes of text, "
            "too few for 3000000000 values");
  // an lzf block's two sizes, compressed and restored, come first
  std::string block(8 + 100, '\0');
  const std::uint32_t sizes[2] = {100, 12000};
  std::memcpy(block.data(), sizes, sizeof sizes);
  const std::string small = std::string(kPcdStart) +
                            "WIDTH 1000\nHEIGHT 1\nPOINTS 1000\n"
                            "DATA binary_compressed\n";
  // 12000 bytes for 1000 points of 12 is right, but lzf restores at most
  // 88 times what it holds, not 120
  EXPECT_EQ(ErrorOfBytes("a.pcd", small + block),
            "line 9: the data is truncated or corrupt: the header announces "
            "1000 points of 12 bytes; its lzf block of 100 bytes claims 12000 "
            "bytes");
  // a block larger than the file
  const std::uint32_t big[2] = {1u << 30, 12000};
  std::memcpy(block.data(), big, sizeof big);
  EXPECT_EQ(ErrorOfBytes("a.pcd", small + block),
            "line 9: the data is truncated or corrupt: the header announces "
            "1000 points of 12 bytes; its lzf block of 1073741824 bytes does "
            "not fit the 108 bytes of data");
}

TEST(CloudHeader, PlyHeaderLinesAreChecked) {
  const std::string ply = "ply\nformat ascii 1.0\n";
  EXPECT_EQ(ErrorOfBytes("a.ply", "ply\n obj_info\nend_header\n"),
            "line 2: a header line starts with a space");
  EXPECT_EQ(
      ErrorOfBytes("a.ply", ply + "element vertex 44294967295\nend_header\n"),
      "line 3: the count '44294967295' is not a count (decimal digits, "
      "at most 4294967295)");
  EXPECT_EQ(ErrorOfBytes("a.ply", ply + "element vertex -4\nend_header\n"),
            "line 3: the count '-4' is not a count (decimal digits, at most "
            "4294967295)");
  EXPECT_EQ(ErrorOfBytes("a.ply", ply + "element vertex 3\nproperty list uchar "
                                        "int idx\nend_header\n"),
            "line 4: a list property of the vertex element is not supported "
            "(a point has fixed fields)");
  EXPECT_EQ(ErrorOfBytes("a.ply", ply + "element vertex 1\nproperty half x\n"
                                        "end_header\n"),
            "line 4: type 'half' is not a PLY type (char, uchar, short, "
            "ushort, int, uint, float, double, int8 … float64)");
  EXPECT_EQ(ErrorOfBytes("a.ply", ply + "element range_grid 4\nend_header\n"),
            "line 3: a range_grid element (an organized PCL cloud) is not "
            "supported; save the cloud unorganized");
  EXPECT_EQ(ErrorOfBytes("a.ply", "ply\nelement vertex 1\nend_header\n"),
            "line 2: an element before the format line");
  EXPECT_EQ(ErrorOfBytes("a.ply", "ply\nformat ascii 1.0\n"),
            "not a PLY file: no end_header line in its first 21 bytes");
  EXPECT_EQ(ErrorOfBytes("a.ply", "plyelement vertex 1\nend_header\n"),
            "line 1: not a PLY file: its first line is not 'ply'");
}

TEST(CloudHeader, PlyVertexPropertiesThatPclMisplacesAreRefused) {
  const std::string ply =
      "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"
      "property float y\nproperty float z\n";
  // PCL writes uchar colours at red's place when it reads blue
  EXPECT_EQ(ErrorOfBytes("a.ply", ply + "property uchar blue\nend_header\n"
                                        "1 2 3 4\n"),
            "line 3: uchar blue of the vertex element: uchar colours are red, "
            "green, blue in this order");
  EXPECT_EQ(
      ErrorOfBytes("a.ply", ply + "property uchar alpha\nproperty uchar "
                                  "red\nproperty uchar green\nproperty uchar "
                                  "blue\nend_header\n1 2 3 4 5 6 7\n"),
      "line 3: uchar alpha of the vertex element comes after the uchar "
      "red, green and blue");
  // the triple, and float colours, are read
  EXPECT_EQ(ErrorOfBytes("a.ply", ply + "property uchar red\nproperty uchar "
                                        "green\nproperty uchar blue\nproperty "
                                        "uchar alpha\nproperty float "
                                        "blue_float\nend_header\n1 2 3 4 5 6 7 "
                                        "8\n"),
            "");
}

TEST(CloudHeader, PlySizesMustAgreeWithTheVertices) {
  const std::string vertices =
      "element vertex 3\nproperty float x\nproperty float y\n"
      "property float z\n";
  // obj_info's organized size is where PCL puts the vertices
  EXPECT_EQ(ErrorOfBytes("a.ply",
                         "ply\nformat ascii 1.0\nobj_info num_cols 1\n"
                         "obj_info num_rows 2\n" +
                             vertices + "end_header\n1 2 3\n4 5 6\n7 8 9\n"),
            "line 9: obj_info num_cols 1 × num_rows 2 is not the 3 vertices");
  EXPECT_EQ(ErrorOfBytes("a.ply", "ply\nformat ascii 1.0\n" + vertices +
                                      "obj_info num_cols 3\nend_header\n"),
            "line 7: obj_info num_cols after the vertex element; it comes "
            "before");
  // a camera element's viewport sets PCL's width and height as it reads
  EXPECT_EQ(
      ErrorOfBytes("a.ply", "ply\nformat ascii 1.0\n" + vertices +
                                "element camera 1\nproperty int viewportx\n"
                                "property int viewporty\nend_header\n"
                                "1 2 3\n4 5 6\n7 8 9\n1 1\n"),
      "1 × 1 points as read (a camera viewport or obj_info), but the "
      "header announces 3");
  // 3 binary rows of 12 bytes need 36
  EXPECT_EQ(ErrorOfBytes("a.ply", "ply\nformat binary_little_endian 1.0\n" +
                                      vertices + "end_header\n" +
                                      std::string(35, '\0')),
            "line 7: the data is truncated or corrupt: the header announces 3 "
            "vertex rows (line 3), which need at least 36 bytes up to there; "
            "the file holds 35 bytes of data");
  EXPECT_EQ(ErrorOfBytes("a.ply", "ply\nformat ascii 1.0\nelement face 5\n" +
                                      vertices + "end_header\n"),
            "line 8: element face (line 3) has 5 rows but no property");
}

// every input with which a fuzzer crashed or hung ReadCloud (tests/fuzz/
// corpus/<target>/regress-*) is refused with a CloudError or read as the
// cloud its header announces, instead of an abort, an escaping exception,
// an allocation of the GBs it claimed or a loop over 2^31 empty rows (run
// under the sanitizers, and ctest's timeout, in the sanitizer tree)
TEST(CloudHeader, FuzzerFindingsAreRefusedOrReadAsAnnounced) {
  int files = 0, refused = 0;
  for (const char* target : {"pcd_fuzz", "ply_fuzz"}) {
    const fs::path dir =
        fs::path(CLIMB_SOURCE_DIR) / "tests/fuzz/corpus" / target;
    for (const auto& entry : fs::directory_iterator(dir)) {
      const std::string name = entry.path().filename().string();
      if (name.rfind("regress-", 0) != 0) continue;
      ++files;
      try {
        CloudReadInfo info;
        const PointCloud c = ReadCloud(entry.path(), &info);
        EXPECT_EQ(c.size() + info.dropped_nonfinite, info.points_in_file)
            << name;
      } catch (const CloudError& e) {
        ++refused;
        EXPECT_EQ(std::string(e.what()).rfind(entry.path().string(), 0), 0u)
            << e.what();
      }
    }
  }
  // the 7 of session 9's short runs, then an allocation of 2 GB and a hang
  EXPECT_GE(files, 9);
  EXPECT_GE(refused, 8);
}

}  // namespace
}  // namespace climb::tem
