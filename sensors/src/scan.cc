#include "sensors/scan.h"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <stdexcept>

#include "models/check.h"
#include "worker.h"

namespace climb::sensors {
namespace {

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

}  // namespace

void ValidateCamera(const CameraParams& c) {
  const char* s = "sensor.camera";
  models::RequireField(c.width >= 16 && c.width <= 4096, s, "width", c.width,
                       "16..4096 pixels");
  models::RequireField(c.height >= 16 && c.height <= 4096, s, "height",
                       c.height, "16..4096 pixels");
  models::RequireField(c.fovy > 0 && c.fovy < M_PI, s, "fovy", c.fovy,
                       "0 < fovy < pi rad");
  models::RequireField(std::isfinite(c.min_range) && c.min_range > 0, s,
                       "min_range", c.min_range, "> 0 m");
  models::RequireField(std::isfinite(c.max_range) && c.max_range > c.min_range,
                       s, "max_range", c.max_range,
                       fmt::format("> min_range = {} m", c.min_range));
}

void ValidateTrajectory(const SensorTrajectory& t) {
  const char* s = "sensor.trajectory";
  models::RequireField(
      t.type == "orbit" || t.type == "poses" || t.type == "eye_in_hand", s,
      "type", t.type, "one of: orbit, poses, eye_in_hand");
  models::RequireField(std::isfinite(t.radius) && t.radius > 0, s, "radius",
                       t.radius, "radius > 0 (m)");
  models::RequireField(std::isfinite(t.height), s, "height", t.height,
                       "a finite number (m)");
  models::RequireField(std::isfinite(t.arc_start), s, "arc_start", t.arc_start,
                       "a finite number (rad)");
  models::RequireField(t.arc >= -2 * M_PI && t.arc <= 2 * M_PI, s, "arc", t.arc,
                       "-2 pi <= arc <= 2 pi (rad)");
  models::RequireField(t.frames >= 1 && t.frames <= 100000, s, "frames",
                       t.frames, "1 <= frames <= 100000");
  models::RequireField(t.gripper == 1 || t.gripper == 2, s, "gripper",
                       t.gripper, "1 or 2");
}

models::CameraIntrinsics Intrinsics(const CameraParams& c) {
  return models::CameraIntrinsics::FromFovy(c.width, c.height, c.fovy);
}

std::vector<Eigen::Isometry3d> TrajectoryPoses(const SensorTrajectory& t) {
  ValidateTrajectory(t);
  std::vector<Eigen::Isometry3d> poses;
  if (t.type == "poses") {
    poses = t.poses;
  } else if (t.type == "orbit") {
    // evenly spaced over the arc, looking at the target
    for (int i = 0; i < t.frames; ++i) {
      const double a =
          t.arc_start + (t.frames > 1 ? t.arc * i / (t.frames - 1) : 0.0);
      const Eigen::Vector3d p(t.target.x() + t.radius * std::cos(a),
                              t.target.y() + t.radius * std::sin(a), t.height);
      poses.push_back(models::LookAtOptical(p, t.target));
    }
  } else {
    throw std::invalid_argument(
        "sensor.trajectory.type = eye_in_hand: poses come from the simulation "
        "(use Scan)");
  }
  if (poses.empty()) {
    throw std::invalid_argument(
        "sensor.trajectory: the trajectory has no poses; give at least one");
  }
  return poses;
}

Eigen::Isometry3d EyeInHandMount() {
  Eigen::Isometry3d X_GO = Eigen::Isometry3d::Identity();
  X_GO.linear() = Eigen::Vector3d(1, -1, -1).asDiagonal();  // z_O = −z_G
  X_GO.translation() = Eigen::Vector3d(0, 0.06, 0.12);
  return X_GO;
}

size_t DropRobotPixels(const models::LabelImage& mask,
                       models::DepthImage* depth) {
  if (mask.width != depth->width || mask.height != depth->height) {
    throw std::invalid_argument(
        fmt::format("DropRobotPixels: a {}x{} mask for a {}x{} depth image",
                    mask.width, mask.height, depth->width, depth->height));
  }
  size_t cleared = 0;
  for (size_t p = 0; p < depth->depth.size(); ++p) {
    const int label = mask.label[p];
    if (label >= kLabelRobotBase && label < kLabelRobotBase + 10000 &&
        depth->depth[p] > 0) {
      depth->depth[p] = 0.0f;
      ++cleared;
    }
  }
  return cleared;
}

bool SeesTruss(const models::Truss& truth, const Eigen::Isometry3d& X_WO,
               const models::CameraIntrinsics& K, double min_range,
               double max_range) {
  const Eigen::Isometry3d X_OW = X_WO.inverse();
  for (const auto& m : truth.members) {
    for (int i = 0; i <= 20; ++i) {
      const Eigen::Vector3d p = X_OW * (m.a + (m.b - m.a) * (i / 20.0));
      if (p.z() < min_range || p.z() > max_range) continue;
      const double u = K.fx * p.x() / p.z() + K.cx,
                   v = K.fy * p.y() / p.z() + K.cy;
      if (u >= -0.5 && u <= K.width - 0.5 && v >= -0.5 && v <= K.height - 0.5)
        return true;
    }
  }
  return false;
}

namespace {

// the intrinsics of a valid sensor configuration that fits the renderer's
// off-screen buffer
models::CameraIntrinsics CheckedIntrinsics(const SensorConfig& cfg,
                                           const Renderer& renderer) {
  ValidateCamera(cfg.camera);
  ValidateTrajectory(cfg.trajectory);
  ValidateNoise(cfg.noise);
  const models::CameraIntrinsics K = Intrinsics(cfg.camera);
  if (K.width > renderer.max_width() || K.height > renderer.max_height()) {
    throw RenderError(fmt::format(
        "sensor.camera {}x{} is larger than the scene's off-screen buffer "
        "{}x{}",
        K.width, K.height, renderer.max_width(), renderer.max_height()));
  }
  return K;
}

// The frames' poses: planned, or produced by moving the robot. For
// eye_in_hand the constructor folds the robot towards the truss, and each
// Place() sweeps it on to that frame's time, so frames are placed in order.
class FramePoses {
 public:
  FramePoses(sim::World& world, const SensorTrajectory& trajectory,
             double frame_interval)
      : world_(world),
        trajectory_(trajectory),
        frame_interval_(frame_interval),
        eye_in_hand_(trajectory.type == "eye_in_hand"),
        camera_gripper_(trajectory.gripper) {
    if (eye_in_hand_) {
      Fold();
    } else {
      planned_ = TrajectoryPoses(trajectory_);
      n_ = static_cast<int>(planned_.size());
    }
    t0_ = world_.time();
  }

  int size() const { return n_; }

  // frame i's timestamp and camera pose X_WO
  void Place(int i, ScanFrame* frame) {
    if (eye_in_hand_) {
      // move along the sweep to this frame's time, then look
      const double target_t = n_ > 1 ? sweep_seconds_ * i / (n_ - 1) : 0.0;
      while (world_.time() - t0_ < target_t - 0.5 * world_.timestep()) {
        models::JointVector q = fold_;
        q[sweep_joint_] +=
            trajectory_.arc *
            std::min((world_.time() - t0_) / sweep_seconds_, 1.0);
        world_.SetJointTargets(q);
        world_.Step();
      }
      frame->timestamp = world_.time();
      frame->X_WO = world_.GraspPose(camera_gripper_) * EyeInHandMount();
    } else {
      frame->timestamp = i * frame_interval_;
      frame->X_WO = planned_[i];
    }
  }

 private:
  // checks that the camera rides on the free gripper, then moves the robot
  // to the sweep's start
  void Fold() {
    if (!world_.has_robot())
      throw std::invalid_argument("eye_in_hand needs a robot in the scene");
    if (world_.HeldMember(camera_gripper_)) {
      throw std::invalid_argument(
          fmt::format("sensor.trajectory.gripper = {}: that gripper holds the "
                      "robot at the start; the "
                      "eye-in-hand camera must ride on the free gripper ({})",
                      camera_gripper_, 3 - camera_gripper_));
    }
    n_ = trajectory_.frames;
    // fold the three T joints by 0.7 rad each (the free gripper turns back
    // towards the truss), then sweep the base's I joint
    fold_[1] = fold_[2] = fold_[3] = 0.7;
    sweep_joint_ = camera_gripper_ == 2 ? 0 : 4;
    fold_[sweep_joint_] = trajectory_.arc_start;
    sim::JointTrajectory approach;
    approach.t = {0.0, 2.5};
    approach.q = {world_.JointPositions(), fold_};
    sim::TrackingOptions settle;
    settle.settle_time = 0.5;
    sim::FollowTrajectory(world_, approach, settle);
    sweep_seconds_ =
        std::max(std::abs(trajectory_.arc) / 0.5, 1e-3);  // 0.5 rad/s
  }

  sim::World& world_;
  const SensorTrajectory& trajectory_;
  const double frame_interval_;
  const bool eye_in_hand_;
  const int camera_gripper_;
  std::vector<Eigen::Isometry3d> planned_;
  int n_{0};
  models::JointVector fold_{models::JointVector::Zero()};
  int sweep_joint_{0};
  double sweep_seconds_{0};
  double t0_{0};  // the simulation's time at the first frame's start
};

// a frame in flight, with the buffers its depth goes through
struct Slot {
  ScanFrame frame;
  std::vector<float> raw;  // GL depth, as read back
  models::DepthImage clean;
};

// renders the slot's frame at its pose: the raw depth, and the RGB image and
// the mask when asked for
void RenderSlot(sim::World& world, Renderer& renderer,
                const models::CameraIntrinsics& K, const ScanOptions& options,
                Slot* slot) {
  ScanFrame& frame = slot->frame;
  renderer.RenderRawDepth(world, frame.X_WO, K, &slot->raw);
  if (options.rgb) frame.rgb = renderer.RenderRgb(world, frame.X_WO, K);
  if (options.masks) frame.mask = renderer.RenderLabels(world, frame.X_WO, K);
}

// the frame's noisy depth from the slot's raw depth: metric depth in image
// order (LinearizeDepth reads only the renderer's fixed near and far planes,
// so it may run on the worker while the renderer draws the next frame);
// beyond the range there is no return to add noise to; noise can push a
// depth across a limit, so the limits apply again after it
void NoisyDepth(const Renderer& renderer, const models::CameraIntrinsics& K,
                const SensorConfig& cfg, std::uint64_t seed, int i,
                Slot* slot) {
  ScanFrame& frame = slot->frame;
  renderer.LinearizeDepth(slot->raw, K.width, K.height, &slot->clean);
  ApplyRangeLimits(&slot->clean, cfg.camera.min_range, cfg.camera.max_range);
  ApplyNoise(slot->clean, K, cfg.noise, seed, static_cast<std::uint64_t>(i),
             &frame.depth, &frame.noise);
  ApplyRangeLimits(&frame.depth, cfg.camera.min_range, cfg.camera.max_range);
}

// the warning for a scan whose frames all miss the truss, naming where to
// look
std::string NeverSeesTheTruss(int frames, const CameraParams& camera) {
  return fmt::format(
      "the camera never sees the truss: none of the {} frames has a member "
      "inside its view "
      "within {}..{} m; check sensor.trajectory (target, radius, height) and "
      "sensor.camera",
      frames, camera.min_range, camera.max_range);
}

}  // namespace

ScanSummary Scan(sim::World& world, Renderer& renderer,
                 const models::Truss& truth, const ScanOptions& options,
                 const std::function<void(const ScanFrame&)>& sink,
                 const std::function<void(int, int)>& progress) {
  const auto start = Clock::now();
  const SensorConfig& cfg = options.sensor;
  const models::CameraIntrinsics K = CheckedIntrinsics(cfg, renderer);
  ScanSummary summary;
  // the frames' poses (for eye_in_hand, this moves the robot to the sweep's
  // start)
  FramePoses poses(world, cfg.trajectory, options.frame_interval);
  const int n = poses.size();

  // two frames in flight: the worker adds noise to one and hands it to the
  // sink while this thread renders the next (their clean depth and noisy
  // buffers are reused: fresh ones cost page faults)
  Slot slots[2];
  double noise_seconds = 0, sink_seconds = 0;  // the worker's
  internal::Worker worker;                     // after what its jobs use
  for (int i = 0; i < n; ++i) {
    Slot& slot = slots[i % 2];
    ScanFrame& frame = slot.frame;
    frame.index = i;
    frame.rgb.reset();
    frame.mask.reset();
    poses.Place(i, &frame);
    if (SeesTruss(truth, frame.X_WO, K, cfg.camera.min_range,
                  cfg.camera.max_range)) {
      ++summary.frames_seeing_truss;
    }
    // this slot's previous frame (i − 2) was finished before frame i − 1
    // was handed over, so its buffers are free
    auto t = Clock::now();
    RenderSlot(world, renderer, K, options, &slot);
    summary.render_seconds += Since(t);
    worker.Run([&, i] {
      auto t = Clock::now();
      NoisyDepth(renderer, K, cfg, options.seed, i, &slot);
      noise_seconds += Since(t);
      t = Clock::now();
      sink(frame);
      sink_seconds += Since(t);
      if (progress) progress(i + 1, n);
    });
    ++summary.frames;
  }
  worker.Wait();
  summary.noise_seconds = noise_seconds;
  summary.sink_seconds = sink_seconds;
  if (summary.frames_seeing_truss == 0)
    summary.warnings.push_back(NeverSeesTheTruss(summary.frames, cfg.camera));
  summary.wall_seconds = Since(start);
  return summary;
}

}  // namespace climb::sensors
