#include "video.h"

#include <fmt/format.h>
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <stdexcept>
#include <system_error>

#include "scenarios/process.h"

namespace climb::cli {

namespace fs = std::filesystem;

void VideoOptions::Validate() const {
  if (width < 16 || height < 16 || width % 2 != 0 || height % 2 != 0) {
    throw std::invalid_argument(
        fmt::format("video: {}x{}; expected an even size of at least 16x16",
                    width, height));
  }
  if (!(fps > 0 && fps <= 120)) {
    throw std::invalid_argument(
        fmt::format("--video-fps {}: expected 0 < fps <= 120", fps));
  }
  // a frame every speed / fps simulated seconds, which the execution allows
  // up to 10 s
  if (!(speed > 0 && speed <= 100 && speed / fps <= 10)) {
    throw std::invalid_argument(fmt::format(
        "--video-speed {} at --video-fps {}: expected 0 < speed <= 100 and "
        "speed / fps <= 10 (simulated seconds between frames)",
        speed, fps));
  }
}

bool HaveFfmpeg() { return !scenarios::FindProgram("ffmpeg").empty(); }

VideoWriter::VideoWriter(fs::path path, const VideoOptions& options)
    : path_(std::move(path)), options_(options) {
  options.Validate();
  partial_ = path_;
  partial_ += ".partial.mp4";
  scenarios::ProcessSpec ffmpeg;
  ffmpeg.argv = {
      "ffmpeg",    "-y",
      "-loglevel", "error",
      "-f",        "rawvideo",
      "-pix_fmt",  "rgb24",
      "-s",        fmt::format("{}x{}", options.width, options.height),
      "-r",        fmt::format("{}", options.fps),
      "-i",        "-",
      "-an",       "-c:v",
      "libx264",   "-preset",
      "veryfast",  "-pix_fmt",
      "yuv420p",   partial_.string()};
  ffmpeg.pipe_input = true;
  ffmpeg.die_with_parent = true;
  // a writer that outlives ffmpeg gets EPIPE, not a deadly SIGPIPE
  ::signal(SIGPIPE, SIG_IGN);
  const scenarios::Process p = scenarios::StartProcess(ffmpeg);
  pid_ = p.pid;
  input_ = p.input;
}

VideoWriter::~VideoWriter() {
  if (pid_ > 0) {
    ::close(input_);
    ::kill(pid_, SIGKILL);
    scenarios::WaitProcess(pid_);
    std::error_code ec;
    fs::remove(partial_, ec);
  }
}

void VideoWriter::Add(const models::RgbImage& frame) {
  if (pid_ <= 0) throw std::runtime_error("video: the writer is finished");
  if (frame.width != options_.width || frame.height != options_.height) {
    throw std::invalid_argument(
        fmt::format("video: a {}x{} frame for a {}x{} video", frame.width,
                    frame.height, options_.width, options_.height));
  }
  const char* data = reinterpret_cast<const char*>(frame.rgb.data());
  std::size_t left = frame.rgb.size();
  while (left > 0) {
    const ssize_t n = ::write(input_, data, left);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0)
      throw std::runtime_error("video: ffmpeg stopped reading frames");
    data += n;
    left -= static_cast<std::size_t>(n);
  }
  ++frames_;
}

void VideoWriter::Finish() {
  if (pid_ <= 0) throw std::runtime_error("video: the writer is finished");
  ::close(input_);
  const int status = scenarios::WaitProcess(pid_);
  pid_ = -1;
  if (!scenarios::Succeeded(status)) {
    std::error_code ec;
    fs::remove(partial_, ec);
    throw std::runtime_error(fmt::format("video: ffmpeg {} writing {}",
                                         scenarios::DescribeWaitStatus(status),
                                         partial_.string()));
  }
  fs::rename(partial_, path_);
}

sensors::TextOverlay FrameCaption(double time, double speed,
                                  const sim::ExecutionFrame& frame) {
  sensors::TextOverlay text;
  text.labels = "time\nstep\ngrasp\nholding";
  std::string step = "start", grasp = "settling on the start grasp";
  if (frame.step > 0) {
    step = fmt::format("{} of {}", frame.step, frame.steps);
    grasp = fmt::format("g{} to {}", frame.swing,
                        frame.target.empty() ? "?" : frame.target);
  }
  std::string holding;
  for (int g = 0; g < 2; ++g) {
    if (frame.held[g].empty()) continue;
    if (!holding.empty()) holding += ", ";
    holding += fmt::format("g{} on {}", g + 1, frame.held[g]);
  }
  text.values = fmt::format("{:.2f} s ({:g}x)\n{}\n{}\n{}", time, speed, step,
                            grasp, holding.empty() ? "nothing" : holding);
  return text;
}

std::function<void(sim::World&, const sim::ExecutionFrame&)> VideoFrames(
    const models::Truss& truss, VideoWriter* writer) {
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
  return [renderer, writer, X_WO](sim::World& world,
                                  const sim::ExecutionFrame& frame) {
    if (!*renderer) *renderer = std::make_unique<sensors::Renderer>(world);
    const VideoOptions& o = writer->options();
    const models::CameraIntrinsics K = models::CameraIntrinsics::FromFovy(
        o.width, o.height, 55.0 * M_PI / 180.0);
    const sensors::TextOverlay text =
        FrameCaption(world.time(), o.speed, frame);
    writer->Add((*renderer)->RenderRgb(world, X_WO, K, &text));
  };
}

}  // namespace climb::cli
