#include "sensors/dataset.h"

#include <fmt/format.h>
#include <lodepng.h>
#include <png.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <utility>

#include "models/files.h"

namespace climb::sensors {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::vector<std::uint8_t> ReadBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw DatasetError(fmt::format("cannot open {}", path.string()));
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::vector<std::uint8_t> Bytes(const std::string& s) {
  return {s.begin(), s.end()};
}

void AppendBytes(png_structp png, png_bytep data, png_size_t n) {
  auto* out = static_cast<std::vector<std::uint8_t>*>(png_get_io_ptr(png));
  out->insert(out->end(), data, data + n);
}
void NoFlush(png_structp) {}
[[noreturn]] void PngError(png_structp, png_const_charp message) {
  throw std::runtime_error(fmt::format("PNG encoding failed: {}", message));
}

// PNG encoding with libpng (zlib level 1, "up" filter): 4.2 ms for a noisy
// 512x424 16-bit depth frame, where lodepng took 10.6–24.7 ms for a 5%
// smaller file; decoding stays with lodepng
std::vector<std::uint8_t> EncodePng(const std::uint8_t* rows, int w, int h,
                                    int channels, int bit_depth) {
  std::vector<std::uint8_t> out;
  out.reserve(static_cast<size_t>(w) * h * channels * (bit_depth / 8) / 2);
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr,
                                            PngError, nullptr);
  if (!png) throw std::runtime_error("png_create_write_struct failed");
  png_infop info = png_create_info_struct(png);
  try {
    if (!info) throw std::runtime_error("png_create_info_struct failed");
    png_set_write_fn(png, &out, AppendBytes, NoFlush);
    png_set_IHDR(png, info, w, h, bit_depth,
                 channels == 1 ? PNG_COLOR_TYPE_GRAY : PNG_COLOR_TYPE_RGB,
                 PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
                 PNG_FILTER_TYPE_DEFAULT);
    png_set_compression_level(png, 1);
    png_set_filter(png, 0, PNG_FILTER_UP);
    png_write_info(png, info);
    const size_t stride = static_cast<size_t>(w) * channels * (bit_depth / 8);
    for (int y = 0; y < h; ++y)
      png_write_row(png, const_cast<png_bytep>(rows + y * stride));
    png_write_end(png, nullptr);
  } catch (...) {
    png_destroy_write_struct(&png, &info);
    throw;
  }
  png_destroy_write_struct(&png, &info);
  return out;
}

std::vector<std::uint8_t> EncodeGrey16(const std::vector<std::uint16_t>& values,
                                       int w, int h) {
  // PNG stores 16-bit samples big-endian (a reused buffer: fresh megabytes
  // per frame cost page faults on this virtual machine)
  thread_local std::vector<std::uint8_t> raw;
  raw.resize(values.size() * 2);
  for (size_t i = 0; i < values.size(); ++i) {
    raw[2 * i] = static_cast<std::uint8_t>(values[i] >> 8);
    raw[2 * i + 1] = static_cast<std::uint8_t>(values[i] & 0xff);
  }
  return EncodePng(raw.data(), w, h, 1, 16);
}

// The largest image the reader decodes, per side: CameraIntrinsics' limit.
constexpr unsigned kMaxPngSide = 8192;

// A PNG's width and height from its header, before anything is decoded:
// lodepng allocates the whole image up front, so a file of 100 bytes that
// claims to be 60000x60000 would cost 7 GB.
std::pair<unsigned, unsigned> PngSize(const std::vector<std::uint8_t>& png,
                                      const std::string& source) {
  unsigned w = 0, h = 0;
  LodePNGState state;
  lodepng_state_init(&state);
  const unsigned error =
      lodepng_inspect(&w, &h, &state, png.data(), png.size());
  lodepng_state_cleanup(&state);
  if (error) {
    throw DatasetError(fmt::format("{}: not a readable PNG: {}", source,
                                   lodepng_error_text(error)));
  }
  return {w, h};
}

// the PNG's pixels as `type` with `bits` per channel, after its header
// says that it is not larger than the reader decodes
std::vector<std::uint8_t> DecodeChecked(const std::vector<std::uint8_t>& png,
                                        const std::string& source,
                                        LodePNGColorType type, unsigned bits,
                                        unsigned* uw, unsigned* uh) {
  const auto [header_w, header_h] = PngSize(png, source);
  if (header_w > kMaxPngSide || header_h > kMaxPngSide) {
    throw DatasetError(
        fmt::format("{}: the PNG is {}x{} pixels; at most {}x{} can be read",
                    source, header_w, header_h, kMaxPngSide, kMaxPngSide));
  }
  std::vector<std::uint8_t> raw;
  const unsigned error = lodepng::decode(raw, *uw, *uh, png, type, bits);
  if (error) {
    throw DatasetError(fmt::format("{}: not a readable PNG: {}", source,
                                   lodepng_error_text(error)));
  }
  return raw;
}

std::vector<std::uint16_t> DecodeGrey16(const std::vector<std::uint8_t>& png,
                                        const std::string& source, int* w,
                                        int* h) {
  unsigned uw = 0, uh = 0;
  const std::vector<std::uint8_t> raw =
      DecodeChecked(png, source, LCT_GREY, 16, &uw, &uh);
  *w = static_cast<int>(uw);
  *h = static_cast<int>(uh);
  std::vector<std::uint16_t> values(size_t(uw) * uh);
  for (size_t i = 0; i < values.size(); ++i) {
    values[i] = static_cast<std::uint16_t>((raw[2 * i] << 8) | raw[2 * i + 1]);
  }
  return values;
}

std::string PoseLine(double t, const Eigen::Isometry3d& X) {
  const Eigen::Quaterniond q(X.rotation());
  const Eigen::Vector3d p = X.translation();
  return fmt::format("{:.6f} {:.9f} {:.9f} {:.9f} {:.9f} {:.9f} {:.9f} {:.9f}",
                     t, p.x(), p.y(), p.z(), q.x(), q.y(), q.z(), q.w());
}

// the non-comment lines of a TUM index file, with their line numbers
std::vector<std::pair<int, std::vector<std::string>>> ReadIndex(
    const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw DatasetError(fmt::format("cannot open {}", path.string()));
  std::vector<std::pair<int, std::vector<std::string>>> rows;
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ss(line);
    std::vector<std::string> fields;
    for (std::string f; ss >> f;) fields.push_back(f);
    if (!fields.empty()) rows.emplace_back(number, fields);
  }
  return rows;
}

double ParseNumber(const std::string& s, const fs::path& file, int line) {
  try {
    size_t used = 0;
    const double v = std::stod(s, &used);
    if (used == s.size() && std::isfinite(v)) return v;
  } catch (const std::exception&) {
  }
  throw DatasetError(fmt::format("{}:{}: '{}' is not a finite number",
                                 file.string(), line, s));
}

}  // namespace

std::vector<std::uint8_t> EncodeDepthPng(const models::DepthImage& depth) {
  std::vector<std::uint16_t> v(depth.depth.size());
  // round half up (depths are ≥ 0; std::round is a libm call per pixel)
  for (size_t i = 0; i < v.size(); ++i) {
    const double units =
        static_cast<double>(depth.depth[i]) * kDepthUnitsPerMetre + 0.5;
    v[i] = depth.depth[i] > 0
               ? static_cast<std::uint16_t>(std::clamp(units, 1.0, 65535.0))
               : 0;
  }
  return EncodeGrey16(v, depth.width, depth.height);
}

models::DepthImage DecodeDepthPng(const std::vector<std::uint8_t>& png,
                                  const std::string& source) {
  int w = 0, h = 0;
  const std::vector<std::uint16_t> v = DecodeGrey16(png, source, &w, &h);
  models::DepthImage d(w, h);
  for (size_t i = 0; i < v.size(); ++i)
    d.depth[i] = static_cast<float>(v[i] / kDepthUnitsPerMetre);
  return d;
}

std::vector<std::uint8_t> EncodeRgbPng(const models::RgbImage& rgb) {
  return EncodePng(rgb.rgb.data(), rgb.width, rgb.height, 3, 8);
}

std::vector<std::uint8_t> EncodeLabelPng(const models::LabelImage& labels) {
  return EncodeGrey16(labels.label, labels.width, labels.height);
}

models::RgbImage DecodeRgbPng(const std::vector<std::uint8_t>& png,
                              const std::string& source) {
  unsigned uw = 0, uh = 0;
  models::RgbImage out;
  out.rgb = DecodeChecked(png, source, LCT_RGB, 8, &uw, &uh);
  out.width = static_cast<int>(uw);
  out.height = static_cast<int>(uh);
  return out;
}

models::LabelImage DecodeLabelPng(const std::vector<std::uint8_t>& png,
                                  const std::string& source) {
  models::LabelImage out;
  out.label = DecodeGrey16(png, source, &out.width, &out.height);
  return out;
}

// --------------------------------------------------------------- writer --

DatasetWriter::DatasetWriter(fs::path dir, const models::CameraIntrinsics& K)
    : dir_(std::move(dir)), K_(K) {
  K_.Validate();
  fs::create_directories(dir_ / "depth");
}

void DatasetWriter::Write(const std::string& relative,
                          const std::vector<std::uint8_t>& bytes) {
  const fs::path target = dir_ / relative;
  fs::create_directories(target.parent_path());
  models::WriteFileAtomically(target, bytes.data(), bytes.size());
  bytes_ += bytes.size();
}

void DatasetWriter::Add(double timestamp, const Eigen::Isometry3d& X_WO,
                        const models::DepthImage& depth,
                        const models::RgbImage* rgb,
                        const models::LabelImage* mask) {
  if (depth.width != K_.width || depth.height != K_.height) {
    throw std::invalid_argument(
        fmt::format("DatasetWriter: depth image {}x{} does not match the "
                    "intrinsics {}x{}",
                    depth.width, depth.height, K_.width, K_.height));
  }
  const std::string stamp = fmt::format("{:.6f}", timestamp);
  const std::string depth_file = "depth/" + stamp + ".png";
  Write(depth_file, EncodeDepthPng(depth));
  depth_lines_.push_back(stamp + " " + depth_file);
  if (rgb) {
    const std::string f = "rgb/" + stamp + ".png";
    Write(f, EncodeRgbPng(*rgb));
    rgb_lines_.push_back(stamp + " " + f);
  }
  if (mask) {
    const std::string f = "mask/" + stamp + ".png";
    Write(f, EncodeLabelPng(*mask));
    mask_lines_.push_back(stamp + " " + f);
  }
  poses_.push_back({timestamp, X_WO});
}

void DatasetWriter::Finish(const std::optional<models::Truss>& truth,
                           const std::string& meta_json) {
  auto index = [&](const std::string& name, const std::string& header,
                   const std::vector<std::string>& lines) {
    std::string text = header;
    for (const auto& l : lines) text += l + "\n";
    Write(name, Bytes(text));
  };
  index("depth.txt",
        "# depth maps (16-bit PNG, 5000 units per metre, 0 = no return)\n# "
        "timestamp filename\n",
        depth_lines_);
  if (!rgb_lines_.empty())
    index("rgb.txt", "# color images\n# timestamp filename\n", rgb_lines_);
  if (!mask_lines_.empty()) {
    index("mask.txt",
          "# instance masks (16-bit PNG): 0 background, member index + 1, "
          "10000 + linker, "
          "20000 ground, 30000 + robot body\n# timestamp filename\n",
          mask_lines_);
  }
  Write("groundtruth.txt",
        Bytes(TumTrajectoryText(
            poses_, "ground truth pose X_WO of the optical frame")));
  const json intrinsics = {{"fx", K_.fx},
                           {"fy", K_.fy},
                           {"cx", K_.cx},
                           {"cy", K_.cy},
                           {"width", K_.width},
                           {"height", K_.height},
                           {"depth_units_per_metre", kDepthUnitsPerMetre}};
  Write("intrinsics.json", Bytes(intrinsics.dump(2) + "\n"));
  if (truth) Write("truss.json", Bytes(models::TrussToJson(*truth)));
  Write("meta.json", Bytes(meta_json));
}

// --------------------------------------------------------------- reader --

namespace {

// the bytes of a dataset's image of `what` ("image", "mask"), after its
// header says that it has the intrinsics' size
std::vector<std::uint8_t> ReadImageOfSize(const fs::path& path,
                                          const models::CameraIntrinsics& K,
                                          const char* what) {
  std::vector<std::uint8_t> png = ReadBytes(path);
  const auto [w, h] = PngSize(png, path.string());
  if (w != static_cast<unsigned>(K.width) ||
      h != static_cast<unsigned>(K.height)) {
    throw DatasetError(
        fmt::format("{}: {} is {}x{} but intrinsics.json says "
                    "{}x{}",
                    path.string(), what, w, h, K.width, K.height));
  }
  return png;
}

}  // namespace

models::DepthImage Dataset::LoadDepth(size_t i) const {
  const fs::path path = dir / frames.at(i).depth_file;
  return DecodeDepthPng(ReadImageOfSize(path, K, "image"), path.string());
}

models::RgbImage Dataset::LoadRgb(size_t i) const {
  if (frames.at(i).rgb_file.empty()) {
    throw DatasetError(fmt::format(
        "{}: depth frame {} has no colour image within the association's "
        "time gap in rgb.txt",
        dir.string(), i));
  }
  const fs::path path = dir / frames[i].rgb_file;
  return DecodeRgbPng(ReadImageOfSize(path, K, "colour image"), path.string());
}

models::LabelImage Dataset::LoadMask(size_t i) const {
  if (frames.at(i).mask_file.empty()) {
    throw DatasetError(
        fmt::format("{}: depth frame {} has no mask", dir.string(), i));
  }
  const fs::path path = dir / frames[i].mask_file;
  return DecodeLabelPng(ReadImageOfSize(path, K, "mask"), path.string());
}

namespace {

// intrinsics.json's width or height: an integer (a cast of 512.5 would
// truncate it, one of 1e20 is undefined); K.Validate() checks the range
int PixelCount(const json& j, const char* key, const fs::path& ipath) {
  const json& v = j[key];
  const bool integer = v.is_number_unsigned() ||
                       (v.is_number_integer() && v.get<std::int64_t>() >= 0);
  if (!integer || v.get<std::uint64_t>() > 1u << 30) {
    throw DatasetError(fmt::format(
        "{}: '{}' is {}; expected a whole number of pixels (1..8192)",
        ipath.string(), key, v.dump()));
  }
  return static_cast<int>(v.get<std::uint64_t>());
}

// intrinsics.json: required (real TUM sequences need one written by hand)
models::CameraIntrinsics ReadIntrinsics(const fs::path& ipath) {
  if (!fs::exists(ipath)) {
    throw DatasetError(
        fmt::format("{}: missing; a TUM RGB-D folder needs an intrinsics.json "
                    "with fx, fy, cx, cy, width, height",
                    ipath.string()));
  }
  models::CameraIntrinsics K;
  try {
    const std::vector<std::uint8_t> bytes = ReadBytes(ipath);
    const json j = json::parse(bytes.begin(), bytes.end());
    for (const char* key : {"fx", "fy", "cx", "cy", "width", "height"}) {
      if (!j.contains(key) || !j[key].is_number()) {
        throw DatasetError(fmt::format("{}: '{}' missing or not a number",
                                       ipath.string(), key));
      }
    }
    K.fx = j["fx"].get<double>();
    K.fy = j["fy"].get<double>();
    K.cx = j["cx"].get<double>();
    K.cy = j["cy"].get<double>();
    K.width = PixelCount(j, "width", ipath);
    K.height = PixelCount(j, "height", ipath);
    if (j.contains("depth_units_per_metre") &&
        j["depth_units_per_metre"] != kDepthUnitsPerMetre) {
      throw DatasetError(
          fmt::format("{}: depth_units_per_metre must be {} (TUM)",
                      ipath.string(), kDepthUnitsPerMetre));
    }
    K.Validate();
  } catch (const json::exception& e) {
    throw DatasetError(
        fmt::format("{}: not valid JSON: {}", ipath.string(), e.what()));
  } catch (const std::invalid_argument& e) {
    throw DatasetError(fmt::format("{}: {}", ipath.string(), e.what()));
  }
  return K;
}

// depth.txt: timestamp filename, one frame a line; at least one
std::vector<DatasetFrame> ReadDepthIndex(const fs::path& dpath) {
  std::vector<DatasetFrame> frames;
  for (const auto& [line, f] : ReadIndex(dpath)) {
    if (f.size() < 2)
      throw DatasetError(fmt::format("{}:{}: expected 'timestamp filename'",
                                     dpath.string(), line));
    DatasetFrame frame;
    frame.timestamp = ParseNumber(f[0], dpath, line);
    frame.depth_file = f[1];
    frames.push_back(frame);
  }
  if (frames.empty())
    throw DatasetError(
        fmt::format("{}: lists no depth frames", dpath.string()));
  return frames;
}

// gives each frame the pose nearest to it in time, when that is within
// max_pose_gap (poses sorted by time; the later one on a tie)
// the index of the time in `times` (sorted) nearest to t, when that is
// within max_gap (the later one on a tie)
std::optional<size_t> Nearest(const std::vector<double>& times, double t,
                              double max_gap) {
  auto it = std::lower_bound(times.begin(), times.end(), t);
  if (it != times.begin() && (it == times.end() || t - *(it - 1) < *it - t))
    --it;
  if (it == times.end() || !(std::abs(*it - t) <= max_gap)) return std::nullopt;
  return static_cast<size_t>(it - times.begin());
}

void AssociatePoses(const std::vector<TimedPose>& poses, double max_pose_gap,
                    std::vector<DatasetFrame>* frames) {
  std::vector<double> times;
  for (const TimedPose& p : poses) times.push_back(p.timestamp);
  for (DatasetFrame& frame : *frames) {
    const auto k = Nearest(times, frame.timestamp, max_pose_gap);
    if (k) frame.X_WO = poses[*k].X_WO;
  }
}

// rgb.txt: each depth frame takes the colour image nearest in time, within
// max_gap (TUM's sensors stamp colour and depth apart; ours alike)
void AssociateRgb(const fs::path& rpath, double max_gap,
                  std::vector<DatasetFrame>* frames) {
  std::vector<std::pair<double, std::string>> rows;
  for (const auto& [line, f] : ReadIndex(rpath)) {
    if (f.size() < 2) {
      throw DatasetError(fmt::format("{}:{}: expected 'timestamp filename'",
                                     rpath.string(), line));
    }
    rows.emplace_back(ParseNumber(f[0], rpath, line), f[1]);
  }
  std::sort(rows.begin(), rows.end());
  std::vector<double> times;
  for (const auto& r : rows) times.push_back(r.first);
  for (DatasetFrame& frame : *frames) {
    const auto k = Nearest(times, frame.timestamp, max_gap);
    if (k) frame.rgb_file = rows[*k].second;
  }
}

// meta.json's robot_in_scene (false when it is not there: another tool's
// meta.json, or ours before the key)
bool RobotInScene(const fs::path& dir) {
  const fs::path mpath = dir / "meta.json";
  const std::vector<std::uint8_t> bytes = ReadBytes(mpath);
  const json j = json::parse(bytes.begin(), bytes.end(), nullptr, false);
  if (j.is_discarded()) {
    throw DatasetError(fmt::format("{}: not valid JSON", mpath.string()));
  }
  const auto it = j.is_object() ? j.find("robot_in_scene") : j.end();
  return it != j.end() && it->is_boolean() && it->get<bool>();
}

// mask.txt (ours): same timestamps as depth, so row i is frame i's mask
void ReadMaskIndex(const fs::path& mpath, std::vector<DatasetFrame>* frames) {
  const auto rows = ReadIndex(mpath);
  for (size_t i = 0; i < rows.size() && i < frames->size(); ++i) {
    if (rows[i].second.size() >= 2) (*frames)[i].mask_file = rows[i].second[1];
  }
}

}  // namespace

std::string TumTrajectoryText(const std::vector<TimedPose>& poses,
                              const std::string& comment) {
  std::string text = "# " + comment + "\n# timestamp tx ty tz qx qy qz qw\n";
  for (const TimedPose& p : poses) text += PoseLine(p.timestamp, p.X_WO) + "\n";
  return text;
}

std::vector<TimedPose> ReadTumTrajectory(const fs::path& gpath) {
  std::vector<TimedPose> poses;
  for (const auto& [line, f] : ReadIndex(gpath)) {
    if (f.size() != 8) {
      throw DatasetError(
          fmt::format("{}:{}: expected 'timestamp tx ty tz qx qy qz qw' (8 "
                      "numbers), got {}",
                      gpath.string(), line, f.size()));
    }
    double v[8];
    for (int i = 0; i < 8; ++i) v[i] = ParseNumber(f[i], gpath, line);
    Eigen::Quaterniond q(v[7], v[4], v[5], v[6]);
    if (std::abs(q.norm() - 1.0) > 1e-3) {
      throw DatasetError(fmt::format("{}:{}: quaternion norm {} is not 1",
                                     gpath.string(), line, q.norm()));
    }
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() = q.normalized().toRotationMatrix();
    X.translation() = Eigen::Vector3d(v[1], v[2], v[3]);
    poses.push_back({v[0], X});
  }
  std::sort(poses.begin(), poses.end(),
            [](const TimedPose& a, const TimedPose& b) {
              return a.timestamp < b.timestamp;
            });
  return poses;
}

Dataset ReadDataset(const fs::path& dir, double max_pose_gap) {
  Dataset ds;
  ds.dir = dir;
  if (!fs::is_directory(dir))
    throw DatasetError(fmt::format("{}: not a dataset folder", dir.string()));
  ds.K = ReadIntrinsics(dir / "intrinsics.json");
  ds.frames = ReadDepthIndex(dir / "depth.txt");
  // the optional files: poses, masks and the true truss
  const fs::path gpath = dir / "groundtruth.txt";
  if (fs::exists(gpath))
    AssociatePoses(ReadTumTrajectory(gpath), max_pose_gap, &ds.frames);
  const fs::path mpath = dir / "mask.txt";
  if (fs::exists(mpath)) ReadMaskIndex(mpath, &ds.frames);
  const fs::path rpath = dir / "rgb.txt";
  if (fs::exists(rpath)) AssociateRgb(rpath, max_pose_gap, &ds.frames);
  if (fs::exists(dir / "truss.json"))
    ds.truth = models::ReadTrussFile((dir / "truss.json").string());
  if (fs::exists(dir / "meta.json")) ds.robot_in_scene = RobotInScene(dir);
  return ds;
}

}  // namespace climb::sensors
