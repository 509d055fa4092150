#include <fmt/format.h>

#include <algorithm>
#include <nlohmann/json.hpp>

#include "scenarios/stages.h"
#include "sensors/renderer.h"
#include "sim/scene.h"
#include "sim/world.h"

#ifndef CLIMBSIM_VERSION
#define CLIMBSIM_VERSION "dev"
#endif

namespace climb::scenarios {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

void Accumulate(const sensors::NoiseSummary& frame,
                sensors::NoiseSummary* total) {
  total->input_returns += frame.input_returns;
  total->grazing_dropped += frame.grazing_dropped;
  total->flying_dropped += frame.flying_dropped;
  total->flying_mixed += frame.flying_mixed;
  total->random_dropped += frame.random_dropped;
}

json NoiseJson(const sensors::NoiseParams& n) {
  if (!n.enabled) return "none";
  return {{"model", n.model},
          {"axial_c0", n.axial_c0},
          {"axial_c1", n.axial_c1},
          {"axial_c2", n.axial_c2},
          {"axial_c3", n.axial_c3},
          {"lateral_sigma_px", n.lateral_sigma_px},
          {"grazing_angle", n.grazing_angle},
          {"drop_flying_pixels", n.drop_flying_pixels},
          {"flying_pixel_threshold", n.flying_pixel_threshold},
          {"dropout", n.dropout}};
}

// meta.json: what made a dataset
std::string MetaJson(const Scenario& sc, const sensors::ScanOptions& scan,
                     const sensors::ScanSummary& summary,
                     const sensors::NoiseSummary& noise,
                     const models::CameraIntrinsics& K,
                     const std::string& gl_renderer) {
  json meta;
  meta["scenario"] = sc.name;
  meta["scenario_file"] = sc.source;
  meta["seed"] = scan.seed;
  meta["frames"] = summary.frames;
  meta["trajectory"] = scan.sensor.trajectory.type;
  meta["camera"] = {{"width", K.width},
                    {"height", K.height},
                    {"fovy", scan.sensor.camera.fovy},
                    {"min_range", scan.sensor.camera.min_range},
                    {"max_range", scan.sensor.camera.max_range}};
  meta["noise"] = NoiseJson(scan.sensor.noise);
  meta["noise_counts"] = {{"returns_before_noise", noise.input_returns},
                          {"grazing_dropped", noise.grazing_dropped},
                          {"flying_dropped", noise.flying_dropped},
                          {"flying_mixed", noise.flying_mixed},
                          {"random_dropped", noise.random_dropped}};
  meta["mask_legend"] = {{"0", "background"},
                         {"1..9999", "member index + 1 (order of truss.json)"},
                         {"10000+i", "linker i"},
                         {"20000", "ground"},
                         {"30000+b", "robot body b (MuJoCo body id)"}};
  meta["warnings"] = summary.warnings;
  // the scene has Climbot at its start: its pixels are labelled in the
  // masks, and a dataset without masks cannot drop them
  meta["robot_in_scene"] = true;
  meta["masks"] = scan.masks;
  json versions = Versions();
  versions["gl_renderer"] = gl_renderer;
  meta["versions"] = versions;
  return meta.dump(2) + "\n";
}

}  // namespace

std::map<std::string, std::string> Versions() {
  return {{"climbsim", CLIMBSIM_VERSION}, {"mujoco", sim::MujocoVersion()}};
}

sensors::ScanOptions DatasetScanOptions(const Scenario& sc,
                                        const DatasetRequest& request) {
  sensors::ScanOptions scan;
  scan.sensor = sc.sensor;
  scan.seed = sc.seed;
  scan.rgb = request.rgb;
  scan.masks = request.masks;
  if (request.noise == "none") {
    scan.sensor.noise.enabled = false;
  } else if (request.noise == "kinect2") {
    scan.sensor.noise.enabled = true;
  } else if (!request.noise.empty()) {
    throw UsageError(fmt::format(
        "noise '{}': expected none, kinect2 or the scenario's (empty)",
        request.noise));
  }
  LimitFrames(request.frames, &scan.sensor.trajectory, request.frames_option);
  return scan;
}

ScanOutcome ScanScenario(
    const Scenario& sc, const sensors::ScanOptions& scan,
    const std::function<void(const sensors::ScanFrame&)>& sink,
    const ProgressFn& progress) {
  sensors::ValidateCamera(scan.sensor.camera);
  sensors::ValidateNoise(scan.sensor.noise);
  const models::CameraIntrinsics K = sensors::Intrinsics(scan.sensor.camera);
  // the true scene, with an off-screen buffer large enough for the camera
  sim::SceneOptions scene_options;
  scene_options.offscreen_width =
      std::max(scene_options.offscreen_width, K.width);
  scene_options.offscreen_height =
      std::max(scene_options.offscreen_height, K.height);
  sim::World world(sim::BuildScene(sc.truss, sc.start, scene_options),
                   sc.source);
  sensors::Renderer renderer(world);
  const sensors::ScanSummary summary =
      sensors::Scan(world, renderer, sc.truss, scan, sink, progress);
  return {summary, 0, K, renderer.gl_renderer()};
}

ScanStageRecord ScanRecordOf(const ScanOutcome& scan,
                             const std::string& dataset) {
  ScanStageRecord r;
  r.dataset = dataset;
  r.frames = scan.summary.frames;
  r.frames_seeing_truss = scan.summary.frames_seeing_truss;
  r.bytes = scan.bytes;
  r.warnings = scan.summary.warnings;
  return r;
}

ScanOutcome ScanToDataset(const Scenario& sc, const sensors::ScanOptions& scan,
                          const fs::path& dir, const ProgressFn& progress) {
  // the camera's own message, before the writer checks the intrinsics
  sensors::ValidateCamera(scan.sensor.camera);
  const models::CameraIntrinsics K = sensors::Intrinsics(scan.sensor.camera);
  sensors::DatasetWriter writer(dir, K);
  sensors::NoiseSummary noise_total;
  ScanOutcome outcome = ScanScenario(
      sc, scan,
      [&](const sensors::ScanFrame& f) {
        writer.Add(f.timestamp, f.X_WO, f.depth, f.rgb ? &*f.rgb : nullptr,
                   f.mask ? &*f.mask : nullptr);
        Accumulate(f.noise, &noise_total);
      },
      progress);
  writer.Finish(sc.truss, MetaJson(sc, scan, outcome.summary, noise_total, K,
                                   outcome.gl_renderer));
  outcome.bytes = writer.bytes_written();
  return outcome;
}

}  // namespace climb::scenarios
