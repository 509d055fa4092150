#include "sensors/dataset.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace climb::sensors {
namespace {

namespace fs = std::filesystem;

fs::path TempDir(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("climb_dataset_test_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

TEST(DepthPng, RoundTripWithinQuantisation) {
  models::DepthImage d(7, 5);
  for (size_t i = 0; i < d.depth.size(); ++i)
    d.depth[i] = 0.5f + 0.1234567f * i;
  d.depth[3] = 0.0f;  // no return stays 0
  const models::DepthImage r = DecodeDepthPng(EncodeDepthPng(d), "mem");
  ASSERT_EQ(r.width, 7);
  ASSERT_EQ(r.height, 5);
  EXPECT_EQ(r.depth[3], 0.0f);
  for (size_t i = 0; i < d.depth.size(); ++i) {
    // 5000 units per metre: rounding error ≤ 0.1 mm (+ float)
    EXPECT_NEAR(r.depth[i], d.depth[i], 0.5 / kDepthUnitsPerMetre + 1e-6) << i;
  }
}

TEST(Dataset, WriterAndReaderRoundTrip) {
  const fs::path dir = TempDir("roundtrip");
  const models::CameraIntrinsics K =
      models::CameraIntrinsics::FromFovy(32, 24, 1.0);
  DatasetWriter writer(dir, K);
  std::vector<Eigen::Isometry3d> poses;
  for (int i = 0; i < 3; ++i) {
    models::DepthImage d(32, 24);
    std::fill(d.depth.begin(), d.depth.end(), 1.0f + i);
    models::LabelImage mask{
        32, 24,
        std::vector<std::uint16_t>(32 * 24, static_cast<std::uint16_t>(i + 1))};
    const Eigen::Isometry3d X = models::LookAtOptical(Eigen::Vector3d(i, -2, 1),
                                                      Eigen::Vector3d(0, 0, 1));
    poses.push_back(X);
    writer.Add(i / 30.0, X, d, nullptr, &mask);
  }
  models::Truss truth;
  truth.members.push_back({"m0", {0, 0, 0.1}, {0, 0, 1.5}, 0.02});
  writer.Finish(truth, "{}\n");
  EXPECT_GT(writer.bytes_written(), 0u);

  const Dataset ds = ReadDataset(dir);
  ASSERT_EQ(ds.frames.size(), 3u);
  EXPECT_EQ(ds.K.width, 32);
  EXPECT_DOUBLE_EQ(ds.K.fx, K.fx);
  ASSERT_TRUE(ds.truth.has_value());
  EXPECT_EQ(ds.truth->members[0].id, "m0");
  for (int i = 0; i < 3; ++i) {
    ASSERT_TRUE(ds.frames[i].X_WO.has_value());
    // poses are written with 9 decimals
    EXPECT_LT(
        (ds.frames[i].X_WO->matrix() - poses[i].matrix()).cwiseAbs().maxCoeff(),
        1e-8);
    EXPECT_NEAR(ds.LoadDepth(i).at(5, 5), 1.0f + i, 1e-4);
    EXPECT_FALSE(ds.frames[i].mask_file.empty());
  }
  // meta.json "{}": nothing says the robot was there
  EXPECT_FALSE(ds.robot_in_scene);
  std::ofstream(dir / "meta.json") << R"({"robot_in_scene": true})";
  EXPECT_TRUE(ReadDataset(dir).robot_in_scene);
  std::ofstream(dir / "meta.json") << "{\"robot_in_scene\": tru";
  try {
    ReadDataset(dir);
    FAIL();
  } catch (const DatasetError& e) {
    EXPECT_NE(std::string(e.what()).find("meta.json: not valid JSON"),
              std::string::npos)
        << e.what();
  }
  fs::remove_all(dir);
}

TEST(Dataset, ReaderNamesFileAndLineOfBadInput) {
  const fs::path dir = TempDir("bad");
  auto expect_error = [&](const std::string& needle) {
    try {
      ReadDataset(dir);
      FAIL() << "expected DatasetError with " << needle;
    } catch (const DatasetError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos)
          << e.what();
    }
  };
  expect_error("intrinsics.json: missing");
  std::ofstream(dir / "intrinsics.json")
      << R"({"fx": 500, "fy": 500, "cx": 15.5, "cy": 11.5, "width": 32, "height": 24})";
  std::ofstream(dir / "depth.txt")
      << "# comment\n0.0 depth/0.png\nabc depth/1.png\n";
  expect_error("depth.txt:3: 'abc' is not a finite number");
  std::ofstream(dir / "depth.txt") << "0.0 depth/0.png\n";
  std::ofstream(dir / "groundtruth.txt") << "0.0 1 2 3 0 0 0\n";
  expect_error("groundtruth.txt:1: expected 'timestamp tx ty tz qx qy qz qw'");
  fs::remove_all(dir);
}

// Seen while writing the dataset fuzz target and confirmed with it
// (tests/fuzz/corpus/dataset_fuzz/regress-width-1e20.bin): nlohmann's
// conversion of "width": 1e20 to an int is undefined behaviour (UBSan
// stopped there), and 32.5 was truncated to 32 without a word. A width or
// height must be a whole number; the message names the file, key and value.
TEST(Dataset, IntrinsicsWidthAndHeightAreWholeNumbers) {
  const fs::path dir = TempDir("pixels");
  std::ofstream(dir / "depth.txt") << "0.0 depth/0.png\n";
  for (const std::string value : {"1e20", "32.5", "-24", "4294967296"}) {
    std::ofstream(dir / "intrinsics.json")
        << R"({"fx": 500, "fy": 500, "cx": 15.5, "cy": 11.5, "width": )"
        << value << R"(, "height": 24})";
    try {
      ReadDataset(dir);
      ADD_FAILURE() << "width " << value << " was read";
    } catch (const DatasetError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("intrinsics.json: 'width' is "), std::string::npos)
          << what;
      EXPECT_NE(what.find("expected a whole number of pixels (1..8192)"),
                std::string::npos)
          << what;
    }
  }
  fs::remove_all(dir);
}

// PNG's CRC-32 (ISO 3309) of n bytes
std::uint32_t Crc32(const std::uint8_t* bytes, size_t n) {
  std::uint32_t c = 0xffffffffu;
  for (size_t i = 0; i < n; ++i) {
    c ^= bytes[i];
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xedb88320u & (0u - (c & 1u)));
  }
  return c ^ 0xffffffffu;
}

// A 16-bit grey PNG whose header claims w x h pixels, with the image data
// of 4 x 4 (far less than the header claims).
std::vector<std::uint8_t> PngClaiming(std::uint32_t w, std::uint32_t h) {
  std::vector<std::uint8_t> png = EncodeDepthPng(models::DepthImage(4, 4));
  // IHDR's 13 bytes follow the 8-byte signature and the chunk's length and
  // type: width and height first (big-endian), its CRC (of type and data)
  // after them
  const auto put = [&](size_t at, std::uint32_t v) {
    for (int i = 0; i < 4; ++i)
      png[at + i] = static_cast<std::uint8_t>(v >> (24 - 8 * i));
  };
  put(16, w);
  put(20, h);
  put(29, Crc32(png.data() + 12, 17));
  return png;
}

// Seen while writing the dataset fuzz target and confirmed with it
// (regress-png-60000x60000.bin: libFuzzer's malloc limit stopped it): a
// 143-byte PNG whose header says 60000x60000 made the reader allocate
// 7.2 GB (lodepng allocates the whole image first) before it compared the
// size with intrinsics.json. The header is now checked first.
TEST(Dataset, AnImageIsCheckedAgainstTheIntrinsicsBeforeItIsDecoded) {
  const fs::path dir = TempDir("huge");
  std::ofstream(dir / "intrinsics.json")
      << R"({"fx": 5, "fy": 5, "cx": 1.5, "cy": 1.5, "width": 4, "height": 4})";
  std::ofstream(dir / "depth.txt") << "0.0 depth/0.png\n";
  fs::create_directories(dir / "depth");
  const std::vector<std::uint8_t> png = PngClaiming(60000, 60000);
  std::ofstream(dir / "depth/0.png", std::ios::binary)
      .write(reinterpret_cast<const char*>(png.data()),
             static_cast<std::streamsize>(png.size()));
  const Dataset ds = ReadDataset(dir);
  try {
    ds.LoadDepth(0);
    ADD_FAILURE() << "a 60000x60000 image was read";
  } catch (const DatasetError& e) {
    EXPECT_NE(std::string(e.what()).find(
                  "depth/0.png: image is 60000x60000 but intrinsics.json "
                  "says 4x4"),
              std::string::npos)
        << e.what();
  }
  // the decoders alone refuse images beyond the intrinsics' largest size
  try {
    DecodeDepthPng(png, "big.png");
    ADD_FAILURE() << "a 60000x60000 image was decoded";
  } catch (const DatasetError& e) {
    EXPECT_NE(std::string(e.what()).find("big.png: the PNG is 60000x60000 "
                                         "pixels; at most 8192x8192"),
              std::string::npos)
        << e.what();
  }
  fs::remove_all(dir);
}

TEST(Dataset, PosesAssociateByNearestTimestamp) {
  // a real TUM sequence: ground truth at its own rate, matched within 20 ms
  const fs::path dir = TempDir("assoc");
  std::ofstream(dir / "intrinsics.json")
      << R"({"fx": 525, "fy": 525, "cx": 319.5, "cy": 239.5, "width": 640, "height": 480})";
  std::ofstream(dir / "depth.txt")
      << "1305031102.160407 depth/a.png\n1305031102.500000 depth/b.png\n";
  std::ofstream(dir / "groundtruth.txt")
      << "1305031102.1500 1.0 0 0 0 0 0 1\n1305031102.1700 2.0 0 0 0 0 0 1\n";
  const Dataset ds = ReadDataset(dir);
  ASSERT_TRUE(ds.frames[0].X_WO.has_value());
  EXPECT_DOUBLE_EQ(ds.frames[0].X_WO->translation().x(), 2.0);  // 9.6 ms away
  EXPECT_FALSE(ds.frames[1].X_WO.has_value());                  // 330 ms: none
  fs::remove_all(dir);
}

TEST(Dataset, ColourImagesRoundTripAndAssociateByNearestTimestamp) {
  const fs::path dir = TempDir("rgb");
  const models::CameraIntrinsics K =
      models::CameraIntrinsics::FromFovy(8, 6, 1.0);
  DatasetWriter writer(dir, K);
  models::RgbImage rgb{8, 6, std::vector<std::uint8_t>(8 * 6 * 3)};
  for (size_t i = 0; i < rgb.rgb.size(); ++i)
    rgb.rgb[i] = static_cast<std::uint8_t>(7 * i);
  models::DepthImage d(8, 6);
  writer.Add(0.0, Eigen::Isometry3d::Identity(), d, &rgb);
  writer.Add(0.1, Eigen::Isometry3d::Identity(), d);  // no colour
  writer.Finish(std::nullopt, "{}\n");
  const Dataset ds = ReadDataset(dir);
  ASSERT_EQ(ds.frames.size(), 2u);
  // PNG is lossless: the same bytes come back
  const models::RgbImage back = ds.LoadRgb(0);
  EXPECT_EQ(back.width, 8);
  EXPECT_EQ(back.height, 6);
  EXPECT_EQ(back.rgb, rgb.rgb);
  // frame 1 at 0.1 s: the only colour image is 100 ms away, beyond 20 ms
  EXPECT_TRUE(ds.frames[1].rgb_file.empty());
  EXPECT_THROW(ds.LoadRgb(1), DatasetError);
  // a TUM sequence stamps colour apart from depth: 15 ms later still matches
  std::ofstream(dir / "rgb.txt")
      << "# c\n0.115 " << ds.frames[0].rgb_file << "\n";
  EXPECT_EQ(ReadDataset(dir).frames[1].rgb_file, ds.frames[0].rgb_file);
  std::ofstream(dir / "rgb.txt") << "0.1\n";
  try {
    ReadDataset(dir);
    FAIL();
  } catch (const DatasetError& e) {
    EXPECT_NE(std::string(e.what()).find("rgb.txt:1: expected 'timestamp "
                                         "filename'"),
              std::string::npos)
        << e.what();
  }
  fs::remove_all(dir);
}

TEST(TumTrajectory, TextRoundTripsAndBadLinesNameFileAndLine) {
  const fs::path dir = TempDir("trajectory");
  std::vector<TimedPose> poses(2);
  poses[0].timestamp = 0.5;
  poses[0].X_WO.translation() = Eigen::Vector3d(1, -2, 0.25);
  poses[1].timestamp = 0.25;  // out of order: the reader sorts by time
  poses[1].X_WO.linear() =
      Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).matrix();
  const std::string text = TumTrajectoryText(poses, "what these poses are");
  EXPECT_EQ(text.substr(0, 59),
            "# what these poses are\n# timestamp tx ty tz qx qy qz qw\n0.5");
  std::ofstream(dir / "t.txt") << text;
  const std::vector<TimedPose> back = ReadTumTrajectory(dir / "t.txt");
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[0].timestamp, 0.25);
  // 9 decimals of position and quaternion
  EXPECT_TRUE(back[0].X_WO.isApprox(poses[1].X_WO, 1e-8));
  EXPECT_TRUE(back[1].X_WO.isApprox(poses[0].X_WO, 1e-8));
  std::ofstream(dir / "bad.txt") << "# c\n0.1 0 0 0 0 0 0 1\n0.2 0 0 0 0 0 0\n";
  try {
    ReadTumTrajectory(dir / "bad.txt");
    FAIL();
  } catch (const DatasetError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.txt:3: expected 'timestamp tx "
                                         "ty tz qx qy qz qw' (8 numbers), "
                                         "got 7"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace climb::sensors
