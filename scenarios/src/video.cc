#include "video.h"

#include <fmt/format.h>
#include <sys/wait.h>

#include <cstdlib>
#include <stdexcept>
#include <system_error>

#include "cli_common.h"
#include "sensors/renderer.h"

namespace climb::cli {

namespace fs = std::filesystem;

bool HaveFfmpeg() {
  return std::system("command -v ffmpeg > /dev/null 2>&1") == 0;
}

VideoWriter::VideoWriter(fs::path path, const VideoOptions& options)
    : path_(std::move(path)), options_(options) {
  if (options.width < 16 || options.height < 16 || options.width % 2 != 0 ||
      options.height % 2 != 0 || !(options.fps > 0 && options.fps <= 120)) {
    throw std::invalid_argument(fmt::format(
        "video: {}x{} at {} fps; expected an even size of at least 16x16 and "
        "0 < fps <= 120",
        options.width, options.height, options.fps));
  }
  partial_ = path_;
  partial_ += ".partial.mp4";
  const std::string command = fmt::format(
      "ffmpeg -y -loglevel error -f rawvideo -pix_fmt rgb24 -s {}x{} -r {} "
      "-i - -an -c:v libx264 -preset veryfast -pix_fmt yuv420p {}",
      options.width, options.height, options.fps,
      ShellQuote(partial_.string()));
  pipe_ = popen(command.c_str(), "w");
  if (!pipe_)
    throw std::runtime_error("video: cannot start ffmpeg (" + command + ")");
}

VideoWriter::~VideoWriter() {
  if (pipe_) {
    pclose(pipe_);
    std::error_code ec;
    fs::remove(partial_, ec);
  }
}

void VideoWriter::Add(const models::RgbImage& frame) {
  if (!pipe_) throw std::runtime_error("video: the writer is finished");
  if (frame.width != options_.width || frame.height != options_.height) {
    throw std::invalid_argument(
        fmt::format("video: a {}x{} frame for a {}x{} video", frame.width,
                    frame.height, options_.width, options_.height));
  }
  if (std::fwrite(frame.rgb.data(), 1, frame.rgb.size(), pipe_) !=
      frame.rgb.size()) {
    throw std::runtime_error("video: ffmpeg stopped reading frames");
  }
  ++frames_;
}

void VideoWriter::Finish() {
  std::FILE* pipe = pipe_;
  pipe_ = nullptr;
  const int status = pipe ? pclose(pipe) : -1;
  if (status == -1 || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::error_code ec;
    fs::remove(partial_, ec);
    throw std::runtime_error(
        fmt::format("video: ffmpeg failed (status {}) writing {}", status,
                    partial_.string()));
  }
  fs::rename(partial_, path_);
}

std::function<void(sim::World&)> VideoFrames(const models::Truss& truss,
                                             VideoWriter* writer) {
  // the camera: in front (−y) of the truss, above it, looking at its centre
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = -lo;
  for (const models::Member& m : truss.members) {
    lo = lo.cwiseMin(m.a).cwiseMin(m.b);
    hi = hi.cwiseMax(m.a).cwiseMax(m.b);
  }
  const Eigen::Vector3d centre = 0.5 * (lo + hi);
  const double span = std::max(1.0, (hi - lo).norm());
  const Eigen::Isometry3d X_WO = models::LookAtOptical(
      centre + span * Eigen::Vector3d(0.5, -1.1, 0.6), centre);
  auto renderer = std::make_shared<std::unique_ptr<sensors::Renderer>>();
  return [renderer, writer, X_WO](sim::World& world) {
    if (!*renderer) *renderer = std::make_unique<sensors::Renderer>(world);
    const VideoOptions& o = writer->options();
    const models::CameraIntrinsics K = models::CameraIntrinsics::FromFovy(
        o.width, o.height, 55.0 * M_PI / 180.0);
    writer->Add((*renderer)->RenderRgb(world, X_WO, K));
  };
}

}  // namespace climb::cli
