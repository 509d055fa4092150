// The header checks that ReadCloud makes before PCL reads a file
// (tem/src/cloud_header.h), through ReadCloud: each hostile header is
// refused with a message naming the file, the line and what is allowed,
// and the inputs with which pcd_fuzz and ply_fuzz crashed PCL give such an
// error instead of a crash.

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>

#include "tem/point_cloud.h"

namespace climb::tem {
namespace {

namespace fs = std::filesystem;

fs::path TempDir() {
  const fs::path d =
      fs::temp_directory_path() /
      ("climb_cloud_header_" +
       std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
       "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// the message of the CloudError that reading `bytes` as file `name` gives,
// the file's path taken off its front; "" when it is read
std::string ErrorOf(const std::string& name, const std::string& bytes) {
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
  EXPECT_EQ(ErrorOf("a.pcd", "DATA\n"), "line 1: no FIELDS line before DATA");
  EXPECT_EQ(ErrorOf("a.pcd", "FIELDS x y z\nPOINTS 4294672950\nDATA ascii\n"),
            "line 2: no SIZE line before POINTS");
  EXPECT_EQ(ErrorOf("a.pcd", std::string(kPcdStart) + "WIDTH -5\n"),
            "line 6: WIDTH '-5' is not a count (decimal digits, at most "
            "4294967295)");
  EXPECT_EQ(ErrorOf("a.pcd", "FIELDS x y z\nSIZE 4 4\n"),
            "line 2: SIZE has 2 values for 3 FIELDS");
  EXPECT_EQ(ErrorOf("a.pcd", "FIELDS x y z\nSIZE 4 4 3\n"),
            "line 2: SIZE 3 is not 1, 2, 4 or 8");
  EXPECT_EQ(ErrorOf("a.pcd", "FIELDS x y z\nSIZE 4 4 2\nTYPE F F F\n"),
            "line 3: TYPE F of SIZE 2: F is 4 or 8 bytes");
  EXPECT_EQ(ErrorOf("a.pcd", std::string(kPcdStart) + "WIDTH 1\nCOUNT 1 1 1\n"),
            "line 7: COUNT comes after WIDTH or twice; the order is VERSION, "
            "FIELDS, SIZE, TYPE, COUNT, WIDTH, HEIGHT, VIEWPOINT, POINTS, "
            "DATA");
  EXPECT_EQ(ErrorOf("a.pcd", std::string(kPcdStart) +
                                 "WIDTH 2\nHEIGHT 3\nPOINTS 5\nDATA ascii\n"),
            "line 9: POINTS 5 is not WIDTH 2 × HEIGHT 3");
  EXPECT_EQ(ErrorOf("a.pcd", std::string(kPcdStart) +
                                 "WIDTH 1\nPOINTS 1\nDATA binary_lzf\n"),
            "line 8: DATA 'binary_lzf' is not ascii, binary or "
            "binary_compressed");
  // PCL reads header lines on after DATA while they begin with a keyword
  EXPECT_EQ(ErrorOf("a.pcd", std::string(kPcdStart) +
                                 "WIDTH 1\nPOINTS 1\nDATA binary\n\n# a\n"
                                 "POINTS 99999999\n"),
            "line 11: the data after DATA begins with 'POINTS 99999999', "
            "which PCL would read as a header line");
  // PCL matches keywords by their first letters: this was VIEWPOINT to it
  EXPECT_EQ(ErrorOf("a.pcd", std::string(kPcdStart) + "VIEWPOINTS 0\n"),
            "line 6: not a PCD file: 'VIEWPOINTS 0' is not a header line "
            "(VERSION, FIELDS, SIZE, TYPE, COUNT, WIDTH, HEIGHT, VIEWPOINT, "
            "POINTS, DATA or a # comment)");
}

TEST(CloudHeader, PcdCountsAreBoundedByTheBytesOfData) {
  const std::string head = std::string(kPcdStart) +
                           "WIDTH 1000000000\nHEIGHT 1\nPOINTS 1000000000\n";
  // 12 GB of binary points in a file of a few bytes
  EXPECT_EQ(ErrorOf("a.pcd", head + "DATA binary\n0123"),
            "line 9: the data is truncated or corrupt: the header announces "
            "1000000000 points of 12 bytes; the file holds 4 bytes of data");
  // 3·10^9 values need 6·10^9 characters at least
  EXPECT_EQ(ErrorOf("a.pcd", head + "DATA ascii\n1 2 3\n"),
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
  EXPECT_EQ(ErrorOf("a.pcd", small + block),
            "line 9: the data is truncated or corrupt: the header announces "
            "1000 points of 12 bytes; its lzf block of 100 bytes claims 12000 "
            "bytes");
  // a block larger than the file
  const std::uint32_t big[2] = {1u << 30, 12000};
  std::memcpy(block.data(), big, sizeof big);
  EXPECT_EQ(ErrorOf("a.pcd", small + block),
            "line 9: the data is truncated or corrupt: the header announces "
            "1000 points of 12 bytes; its lzf block of 1073741824 bytes does "
            "not fit the 108 bytes of data");
}

TEST(CloudHeader, PlyHeaderLinesAreChecked) {
  const std::string ply = "ply\nformat ascii 1.0\n";
  EXPECT_EQ(ErrorOf("a.ply", "ply\n obj_info\nend_header\n"),
            "line 2: a header line starts with a space");
  EXPECT_EQ(ErrorOf("a.ply", ply + "element vertex 44294967295\nend_header\n"),
            "line 3: the count '44294967295' is not a count (decimal digits, "
            "at most 4294967295)");
  EXPECT_EQ(ErrorOf("a.ply", ply + "element vertex -4\nend_header\n"),
            "line 3: the count '-4' is not a count (decimal digits, at most "
            "4294967295)");
  EXPECT_EQ(ErrorOf("a.ply", ply + "element vertex 3\nproperty list uchar "
                                   "int idx\nend_header\n"),
            "line 4: a list property of the vertex element is not supported "
            "(a point has fixed fields)");
  EXPECT_EQ(ErrorOf("a.ply", ply + "element vertex 1\nproperty half x\n"
                                   "end_header\n"),
            "line 4: type 'half' is not a PLY type (char, uchar, short, "
            "ushort, int, uint, float, double, int8 … float64)");
  EXPECT_EQ(ErrorOf("a.ply", ply + "element range_grid 4\nend_header\n"),
            "line 3: a range_grid element (an organized PCL cloud) is not "
            "supported; save the cloud unorganized");
  EXPECT_EQ(ErrorOf("a.ply", "ply\nelement vertex 1\nend_header\n"),
            "line 2: an element before the format line");
  EXPECT_EQ(ErrorOf("a.ply", "ply\nformat ascii 1.0\n"),
            "not a PLY file: no end_header line in its first 21 bytes");
  EXPECT_EQ(ErrorOf("a.ply", "plyelement vertex 1\nend_header\n"),
            "line 1: not a PLY file: its first line is not 'ply'");
}

TEST(CloudHeader, PlyVertexPropertiesThatPclMisplacesAreRefused) {
  const std::string ply =
      "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"
      "property float y\nproperty float z\n";
  // PCL writes uchar colours at red's place when it reads blue
  EXPECT_EQ(ErrorOf("a.ply", ply + "property uchar blue\nend_header\n"
                                   "1 2 3 4\n"),
            "line 3: uchar blue of the vertex element: uchar colours are red, "
            "green, blue in this order");
  EXPECT_EQ(ErrorOf("a.ply", ply + "property uchar alpha\nproperty uchar "
                                   "red\nproperty uchar green\nproperty uchar "
                                   "blue\nend_header\n1 2 3 4 5 6 7\n"),
            "line 3: uchar alpha of the vertex element comes after the uchar "
            "red, green and blue");
  // the triple, and float colours, are read
  EXPECT_EQ(ErrorOf("a.ply", ply + "property uchar red\nproperty uchar "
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
  EXPECT_EQ(ErrorOf("a.ply", "ply\nformat ascii 1.0\nobj_info num_cols 1\n"
                             "obj_info num_rows 2\n" +
                                 vertices + "end_header\n1 2 3\n4 5 6\n7 8 9\n"),
            "line 9: obj_info num_cols 1 × num_rows 2 is not the 3 vertices");
  EXPECT_EQ(ErrorOf("a.ply", "ply\nformat ascii 1.0\n" + vertices +
                                 "obj_info num_cols 3\nend_header\n"),
            "line 7: obj_info num_cols after the vertex element; it comes "
            "before");
  // a camera element's viewport sets PCL's width and height as it reads
  EXPECT_EQ(ErrorOf("a.ply", "ply\nformat ascii 1.0\n" + vertices +
                                 "element camera 1\nproperty int viewportx\n"
                                 "property int viewporty\nend_header\n"
                                 "1 2 3\n4 5 6\n7 8 9\n1 1\n"),
            "1 × 1 points as read (a camera viewport or obj_info), but the "
            "header announces 3");
  // 3 binary rows of 12 bytes need 36
  EXPECT_EQ(ErrorOf("a.ply", "ply\nformat binary_little_endian 1.0\n" +
                                 vertices + "end_header\n" +
                                 std::string(35, '\0')),
            "line 7: the data is truncated or corrupt: the header announces 3 "
            "vertex rows (line 3), which need at least 36 bytes up to there; "
            "the file holds 35 bytes of data");
  EXPECT_EQ(ErrorOf("a.ply", "ply\nformat ascii 1.0\nelement face 5\n" +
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
