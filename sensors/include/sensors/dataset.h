#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "models/camera.h"
#include "models/truss.h"

namespace climb::sensors {

/// A dataset that cannot be read (missing file, malformed line, bad PNG).
/// The message names the file and line.
class DatasetError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// TUM RGB-D depth scale: 5000 units per metre, 0 = no return.
inline constexpr double kDepthUnitsPerMetre = 5000.0;

/// 16-bit greyscale PNG of a depth image (round(z · 5000), clamped to 65535).
std::vector<std::uint8_t> EncodeDepthPng(const models::DepthImage& depth);
models::DepthImage DecodeDepthPng(const std::vector<std::uint8_t>& png,
                                  const std::string& source);
std::vector<std::uint8_t> EncodeRgbPng(const models::RgbImage& rgb);
/// An 8-bit colour PNG (grey or RGB, with or without alpha) as RGB.
models::RgbImage DecodeRgbPng(const std::vector<std::uint8_t>& png,
                              const std::string& source);
std::vector<std::uint8_t> EncodeLabelPng(const models::LabelImage& labels);
models::LabelImage DecodeLabelPng(const std::vector<std::uint8_t>& png,
                                  const std::string& source);

/// One pose of a TUM trajectory file: groundtruth.txt, or the trajectory.txt
/// that `map` writes. A line is "timestamp tx ty tz qx qy qz qw": the pose
/// X_WO of the optical frame at `timestamp` seconds.
struct TimedPose {
  double timestamp{0};
  Eigen::Isometry3d X_WO{Eigen::Isometry3d::Identity()};
};
/// The text of a TUM trajectory file: `comment` (one "# " line), the
/// format line, one line per pose.
std::string TumTrajectoryText(const std::vector<TimedPose>& poses,
                              const std::string& comment);
/// Reads a TUM trajectory file, sorted by time. Throws DatasetError naming
/// the file and line of a malformed line or a quaternion whose norm is not 1.
std::vector<TimedPose> ReadTumTrajectory(const std::filesystem::path& file);

/// Writes a TUM RGB-D dataset into `dir` (which must exist): depth/, rgb/,
/// mask/, depth.txt, rgb.txt, groundtruth.txt (X_WO), intrinsics.json,
/// truss.json, meta.json. Each file goes to a temporary name first.
class DatasetWriter {
 public:
  DatasetWriter(std::filesystem::path dir, const models::CameraIntrinsics& K);
  /// Adds one frame at `timestamp` seconds seen from X_WO.
  void Add(double timestamp, const Eigen::Isometry3d& X_WO,
           const models::DepthImage& depth,
           const models::RgbImage* rgb = nullptr,
           const models::LabelImage* mask = nullptr);
  /// Writes the index files, truss.json (when given) and meta.json text.
  void Finish(const std::optional<models::Truss>& truth,
              const std::string& meta_json);
  std::uint64_t bytes_written() const { return bytes_; }
  size_t frames() const { return depth_lines_.size(); }

 private:
  void Write(const std::string& relative,
             const std::vector<std::uint8_t>& bytes);
  std::filesystem::path dir_;
  models::CameraIntrinsics K_;
  std::vector<std::string> depth_lines_, rgb_lines_, mask_lines_;
  std::vector<TimedPose> poses_;
  std::uint64_t bytes_{0};
};

/// One depth frame of a dataset.
struct DatasetFrame {
  double timestamp{0};
  std::string depth_file;                 // relative to the dataset folder
  std::optional<Eigen::Isometry3d> X_WO;  // ground-truth pose, when known
  std::string mask_file;                  // empty when there is none
  std::string rgb_file;                   // empty when there is none
};

/// A TUM RGB-D dataset with an intrinsics.json, ours or a real one.
struct Dataset {
  std::filesystem::path dir;
  models::CameraIntrinsics K;
  std::vector<DatasetFrame> frames;
  std::optional<models::Truss> truth;  // truss.json, when present
  /// meta.json (ours) says the scene had the robot in it: without masks
  /// its pixels cannot be told from the truss's
  bool robot_in_scene{false};

  models::DepthImage LoadDepth(size_t i) const;
  /// The instance mask of frame i; throws DatasetError when it has none.
  models::LabelImage LoadMask(size_t i) const;
  /// The colour image of frame i; throws DatasetError when it has none.
  models::RgbImage LoadRgb(size_t i) const;
};

/// Reads `dir`: intrinsics.json (fx, fy, cx, cy, width, height), depth.txt,
/// and when present groundtruth.txt (each depth frame takes the pose with the
/// nearest timestamp within `max_pose_gap` seconds, as TUM's associate.py),
/// mask.txt, rgb.txt (each depth frame takes the colour image nearest in
/// time within `max_pose_gap`), truss.json and meta.json's robot_in_scene.
/// Throws DatasetError naming file and line.
Dataset ReadDataset(const std::filesystem::path& dir,
                    double max_pose_gap = 0.02);

}  // namespace climb::sensors
