#pragma once

// climbsim run --video: the climb rendered off-screen (OSMesa) and encoded
// to MP4 by ffmpeg (Debian package ffmpeg), fed through a pipe.

#include <sys/types.h>

#include <Eigen/Geometry>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>

#include "models/camera.h"
#include "models/truss.h"
#include "sensors/renderer.h"
#include "sim/execution.h"
#include "sim/world.h"

namespace climb::cli {

struct VideoOptions {
  int width{640};
  int height{480};
  double fps{25};   // frames per second of the video
  double speed{4};  // simulated seconds per second of the video

  /// Throws std::invalid_argument naming the option, value and range.
  void Validate() const;
};

/// Whether ffmpeg is on the PATH.
bool HaveFfmpeg();

/// Encodes RGB frames into an MP4 (H.264, yuv420p, plays everywhere),
/// written to "<path>.partial.mp4" and renamed to `path` by Finish(); a
/// writer destroyed before Finish() leaves nothing behind.
class VideoWriter {
 public:
  /// Throws std::runtime_error when ffmpeg cannot be started.
  VideoWriter(std::filesystem::path path, const VideoOptions& options);
  ~VideoWriter();
  VideoWriter(const VideoWriter&) = delete;
  VideoWriter& operator=(const VideoWriter&) = delete;

  void Add(const models::RgbImage& frame);
  /// Closes the pipe; throws std::runtime_error when ffmpeg failed.
  void Finish();
  int frames() const { return frames_; }
  const VideoOptions& options() const { return options_; }

 private:
  std::filesystem::path path_;
  std::filesystem::path partial_;
  VideoOptions options_;
  pid_t pid_{-1};  // ffmpeg
  int input_{-1};  // the write end of its stdin
  int frames_{0};
};

/// The caption of a video frame: simulated time, the step under way, its
/// planned grasp and what each gripper holds.
sensors::TextOverlay FrameCaption(double time, double speed,
                                  const sim::ExecutionFrame& frame);

/// A frame callback for sim::ExecutionOptions::on_frame (to be called every
/// speed / fps simulated seconds): renders the world (whose scene should
/// carry the modelled members as overlays) from a fixed camera looking at
/// the truss from the front and above, captioned, into `writer`. The
/// renderer is made on the first frame, on the calling thread.
std::function<void(sim::World&, const sim::ExecutionFrame&)> VideoFrames(
    const models::Truss& truss, VideoWriter* writer);

}  // namespace climb::cli
