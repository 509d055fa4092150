#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "models/camera.h"
#include "models/truss.h"
#include "sensors/noise.h"
#include "sensors/renderer.h"
#include "sensors/sensor_config.h"
#include "sim/world.h"

namespace climb::sensors {

/// Intrinsics of the configured camera (square pixels, centred).
models::CameraIntrinsics Intrinsics(const CameraParams& camera);
/// Throws models::FieldError (a std::invalid_argument) naming the bad field
/// (sensor.camera.*), its value and the allowed range.
void ValidateCamera(const CameraParams& camera);
/// The same for the trajectory (sensor.trajectory.*): a known type, radius
/// > 0, |arc| <= 2π, 1..100000 frames, gripper 1 or 2, finite numbers.
/// Whether the poses fit the type is TrajectoryPoses's and Scan's to check.
void ValidateTrajectory(const SensorTrajectory& trajectory);

/// X_WO of every frame of an orbit or explicit-poses trajectory. Throws
/// std::invalid_argument for a field ValidateTrajectory rejects, an empty
/// trajectory or eye_in_hand (those poses come from the simulation: see
/// Scan).
std::vector<Eigen::Isometry3d> TrajectoryPoses(
    const SensorTrajectory& trajectory);

/// Pose of the eye-in-hand camera in its gripper's grasp frame: 0.12 m up
/// the gripper housing, 0.06 m to the side, looking out through the jaws.
Eigen::Isometry3d EyeInHandMount();

struct ScanOptions {
  SensorConfig sensor;
  std::uint64_t seed{1};
  bool rgb{false};
  bool masks{false};
  /// Timestamps of orbit / pose frames are i · frame_interval (s).
  double frame_interval{1.0 / 30.0};
};

struct ScanFrame {
  int index{0};
  double timestamp{0};
  Eigen::Isometry3d X_WO{Eigen::Isometry3d::Identity()};
  models::DepthImage depth;  // noisy (or exact for noise: none), range-limited
  std::optional<models::RgbImage> rgb;
  std::optional<models::LabelImage> mask;
  NoiseSummary noise;
};

struct ScanSummary {
  int frames{0};
  int frames_seeing_truss{0};  // some member inside the view and range
  double render_seconds{0};
  double noise_seconds{0};
  double sink_seconds{0};  // time spent in the callback (e.g. writing)
  double wall_seconds{0};
  std::vector<std::string> warnings;
};

/// Renders the configured trajectory in `world` (its scene must be the one
/// the renderer was made for) and hands every frame to `sink`. For
/// eye_in_hand, the robot folds towards the truss and sweeps its base I
/// joint over [arc_start, arc_start + arc] while the camera on the free
/// gripper records. `truth` is used for the "camera never sees the truss"
/// warning. `progress(i, n)` is called after each frame.
///
/// The noise model, `sink` and `progress` run on a worker thread while the
/// next frame renders: they are called one at a time and in frame order,
/// but not on the caller's thread, and must not touch `world` or
/// `renderer`. An exception from `sink` ends the scan and is rethrown.
ScanSummary Scan(sim::World& world, Renderer& renderer,
                 const models::Truss& truth, const ScanOptions& options,
                 const std::function<void(const ScanFrame&)>& sink,
                 const std::function<void(int, int)>& progress = {});

/// Robot self-filtering: clears the depth of the pixels that `mask` labels
/// as a robot body (the robot is not truss). Returns how many it cleared.
/// Throws std::invalid_argument when the images differ in size.
size_t DropRobotPixels(const models::LabelImage& mask,
                       models::DepthImage* depth);

/// True when some sampled point of some member lies in front of the camera,
/// inside the image and within [min_range, max_range] (occlusion ignored).
bool SeesTruss(const models::Truss& truth, const Eigen::Isometry3d& X_WO,
               const models::CameraIntrinsics& K, double min_range,
               double max_range);

}  // namespace climb::sensors
