// climbsim: the command-line front end of the testbed (design.md, "The CLI").
// Exit codes: 0 success (a failed climb is a result), 2 bad input, 1 crash.

#include <fmt/format.h>
#include <mujoco/mujoco.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>

#include "cli_common.h"
#include "eval_command.h"
#include "model_command.h"
#include "models/truss.h"
#include "output_dir.h"
#include "plan_command.h"
#include "planner/motion.h"
#include "planner/planner.h"
#include "report_command.h"
#include "scenarios/climb.h"
#include "scenarios/scenario.h"
#include "sensors/dataset.h"
#include "sensors/renderer.h"
#include "sensors/scan.h"
#include "sim/scene.h"
#include "sim/world.h"
#include "tem/modelling.h"
#include "video.h"

#ifndef CLIMBSIM_VERSION
#define CLIMBSIM_VERSION "dev"
#endif

namespace climb {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

using cli::IntegerIn;
using cli::IsBadInput;
using cli::kDefaultScenario;
using cli::kExitBadInput;
using cli::Load;
using cli::UsageError;
using cli::Versions;

// SIGINT / SIGTERM: set by the handler, checked between frames and steps;
// unwinding then removes the staging folder (nothing half-written is left)
// set by the handler, read on any thread (Scan's progress runs on its worker)
std::atomic<int> g_signal{0};
static_assert(std::atomic<int>::is_always_lock_free,
              "the signal handler needs a lock-free atomic");
extern "C" void OnSignal(int sig) { g_signal = sig; }

struct Interrupted {
  int signal;
};

void CheckInterrupted() {
  if (g_signal != 0) throw Interrupted{g_signal};
}

std::string Dump(const json& j) { return j.dump(2) + "\n"; }

// ------------------------------------------------------------ scene --

struct SceneArgs {
  std::string scenario = kDefaultScenario;
  std::string out;
};

int RunScene(const SceneArgs& args) {
  const auto t0 = std::chrono::steady_clock::now();
  const scenarios::Scenario sc = Load(args.scenario);
  const std::string xml = sim::BuildScene(sc.truss, sc.start);
  // prove the scene compiles before anything is written
  const sim::World world(xml, sc.source);
  scenarios::StagedOutputDir out(args.out);
  out.WriteFile("scene.xml", xml);
  out.WriteFile("truss.json", models::TrussToJson(sc.truss));
  out.Commit();
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
          .count();
  fmt::print(
      "scene of '{}': {} members, {} linkers, robot held by gripper {} on {}\n",
      sc.name, sc.truss.members.size(), sc.truss.linkers.size(),
      sc.start.gripper, sc.start.member);
  fmt::print("wrote {}/scene.xml and {}/truss.json ({:.3f} s)\n",
             out.final_dir().string(), out.final_dir().string(), seconds);
  fmt::print("open it with: mujoco-simulate {}/scene.xml\n",
             out.final_dir().string());
  return 0;
}

// ---------------------------------------------------------- dataset --

struct DatasetArgs {
  std::string scenario = kDefaultScenario;
  std::string out;
  int frames = -1;  // default: the scenario's
  bool rgb = false;
  bool masks = false;
  std::string noise;  // default: the scenario's
  long long seed = -1;
};

// A progress line that rewrites itself on a terminal and prints plain lines
// (every 10%) otherwise.
class Progress {
 public:
  explicit Progress(std::string label)
      : label_(std::move(label)),
        tty_(isatty(2)),
        start_(std::chrono::steady_clock::now()) {}
  // frames per second are counted from construction
  void Update(int done, int total) {
    CheckInterrupted();
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start_)
            .count();
    const double fps = seconds > 0 ? done / seconds : 0.0;
    if (tty_) {
      fmt::print(stderr, "\r{} {}/{} frames ({:.1f} frames/s)", label_, done,
                 total, fps);
      if (done == total) fmt::print(stderr, "\n");
    } else if (done == total || done * 10 / total != (done - 1) * 10 / total) {
      fmt::print(stderr, "{} {}/{} frames ({:.1f} frames/s)\n", label_, done,
                 total, fps);
    }
  }

 private:
  std::string label_;
  bool tty_;
  std::chrono::steady_clock::time_point start_;
};

struct ScanResult {
  sensors::ScanSummary summary;
  std::uint64_t bytes{0};
  models::CameraIntrinsics K;
};

// Renders the scenario's sensor trajectory in the true scene (robot at its
// start) and writes it as a TUM RGB-D dataset into `dir`.
ScanResult WriteScan(const scenarios::Scenario& sc,
                     const sensors::ScanOptions& scan,
                     const std::filesystem::path& dir,
                     const std::string& label) {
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

  sensors::DatasetWriter writer(dir, K);
  Progress progress(label);
  sensors::NoiseSummary noise_total;
  const sensors::ScanSummary summary = sensors::Scan(
      world, renderer, sc.truss, scan,
      [&](const sensors::ScanFrame& f) {
        writer.Add(f.timestamp, f.X_WO, f.depth, f.rgb ? &*f.rgb : nullptr,
                   f.mask ? &*f.mask : nullptr);
        noise_total.input_returns += f.noise.input_returns;
        noise_total.grazing_dropped += f.noise.grazing_dropped;
        noise_total.flying_dropped += f.noise.flying_dropped;
        noise_total.flying_mixed += f.noise.flying_mixed;
        noise_total.random_dropped += f.noise.random_dropped;
      },
      [&](int done, int total) { progress.Update(done, total); });

  // meta.json: what made this dataset
  const auto& n = scan.sensor.noise;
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
  meta["noise"] =
      n.enabled ? json{{"model", n.model},
                       {"axial_c0", n.axial_c0},
                       {"axial_c1", n.axial_c1},
                       {"axial_c2", n.axial_c2},
                       {"axial_c3", n.axial_c3},
                       {"lateral_sigma_px", n.lateral_sigma_px},
                       {"grazing_angle", n.grazing_angle},
                       {"drop_flying_pixels", n.drop_flying_pixels},
                       {"flying_pixel_threshold", n.flying_pixel_threshold},
                       {"dropout", n.dropout}}
                : json("none");
  meta["noise_counts"] = {{"returns_before_noise", noise_total.input_returns},
                          {"grazing_dropped", noise_total.grazing_dropped},
                          {"flying_dropped", noise_total.flying_dropped},
                          {"flying_mixed", noise_total.flying_mixed},
                          {"random_dropped", noise_total.random_dropped}};
  meta["mask_legend"] = {{"0", "background"},
                         {"1..9999", "member index + 1 (order of truss.json)"},
                         {"10000+i", "linker i"},
                         {"20000", "ground"},
                         {"30000+b", "robot body b (MuJoCo body id)"}};
  meta["warnings"] = summary.warnings;
  json versions = Versions();
  versions["gl_renderer"] = renderer.gl_renderer();
  meta["versions"] = versions;
  writer.Finish(sc.truss, Dump(meta));
  return {summary, writer.bytes_written(), K};
}

// --frames replaces the trajectory's frame count (the first N of a pose list)
void LimitFrames(int frames, sensors::SensorTrajectory* t) {
  if (frames < 0) return;
  if (frames < 1 || frames > 100000)
    throw UsageError(fmt::format("--frames {}: expected 1..100000", frames));
  if (t->type == "poses") {
    if (frames > static_cast<int>(t->poses.size())) {
      throw UsageError(
          fmt::format("--frames {}: the scenario lists only {} poses", frames,
                      t->poses.size()));
    }
    t->poses.resize(frames);
  }
  t->frames = frames;
}

int RunDataset(const DatasetArgs& args) {
  // --seed is the scenario's seed, as for `run`
  scenarios::Scenario sc =
      args.seed >= 0
          ? Load(args.scenario, static_cast<std::uint64_t>(args.seed))
          : Load(args.scenario);
  sensors::ScanOptions scan;
  scan.sensor = sc.sensor;
  scan.seed = sc.seed;
  scan.rgb = args.rgb;
  scan.masks = args.masks;
  if (args.noise == "none") scan.sensor.noise.enabled = false;
  if (args.noise == "kinect2") scan.sensor.noise.enabled = true;
  LimitFrames(args.frames, &scan.sensor.trajectory);
  scenarios::StagedOutputDir out(args.out);
  const ScanResult result = WriteScan(sc, scan, out.staging(), "dataset:");
  out.Commit();
  const sensors::ScanSummary& summary = result.summary;
  const models::CameraIntrinsics& K = result.K;
  const auto& n = scan.sensor.noise;
  const double seconds = summary.wall_seconds;
  fmt::print(
      "dataset of '{}': {} frames ({}x{}, {} trajectory, noise {}) in {:.2f} "
      "s, "
      "{:.1f} frames/s, {:.1f} MB written\n",
      sc.name, summary.frames, K.width, K.height, scan.sensor.trajectory.type,
      n.enabled ? n.model : "none", seconds,
      summary.frames / std::max(seconds, 1e-9), result.bytes / 1e6);
  fmt::print("  time: render {:.2f} s, noise {:.2f} s, encode+write {:.2f} s\n",
             summary.render_seconds, summary.noise_seconds,
             summary.sink_seconds);
  fmt::print("  {} of {} frames see the truss\n", summary.frames_seeing_truss,
             summary.frames);
  for (const auto& w : summary.warnings) fmt::print("  warning: {}\n", w);
  fmt::print("wrote {}\n", out.final_dir().string());
  return 0;
}

// -------------------------------------------------------------- run --

struct RunArgs {
  std::string scenario = kDefaultScenario;
  std::string out = "out/run";
  std::string model = "tem";
  long long seed = -1;
  int frames = -1;           // default: the scenario's trajectory
  double time_limit = 60.0;  // the planner's safety net (its budget is fixed)
  bool video = false;
  double video_fps = 25;
  bool open_loop = false;
};

// The height of the ground seen by the modelling: the lowest near-horizontal
// plane it removed (empty when it removed none).
std::optional<double> GroundFromPlanes(const tem::InitialResult& initial) {
  std::optional<double> ground;
  for (const tem::PlaneInfo& p : initial.planes) {
    const Eigen::Vector3d n = p.coefficients.head<3>();
    if (std::abs(n.z()) < 0.95 * n.norm()) continue;
    const double z = -p.coefficients[3] / n.z();
    if (!ground || z < *ground) ground = z;
  }
  return ground;
}

json EvaluationSummary(const tem::Evaluation& e) {
  return {{"members", e.model_members},
          {"recall", e.recall},
          {"precision", e.precision},
          {"split", e.split},
          {"merged", e.merged},
          {"mean_relative_length_error", e.mean_relative_length_error},
          {"mean_length_error", e.mean_length_error},
          {"mean_midpoint_distance", e.mean_midpoint_distance},
          {"mean_axis_angle", e.mean_axis_angle},
          {"mean_radius_error", e.mean_radius_error},
          {"mean_axis_offset", e.mean_axis_offset},
          {"max_axis_offset", e.max_axis_offset}};
}

json ExecutionJson(const sim::ExecutionResult& e) {
  json steps = json::array();
  for (const sim::StepRecord& r : e.steps) {
    steps.push_back({{"swing_gripper", r.swing},
                     {"member", r.member},
                     {"radial_offset", r.radial_offset},
                     {"angle_offset", r.angle_offset},
                     {"s", r.s},
                     {"simulated_seconds", r.simulated_seconds},
                     {"max_tracking_error", r.max_tracking_error},
                     {"touches", r.touches},
                     {"replan", r.replan}});
  }
  return {{"success", e.success},
          {"steps_executed", e.steps.size()},
          {"simulated_seconds", e.simulated_seconds},
          {"wall_seconds", e.wall_seconds},
          {"real_time_factor",
           e.simulated_seconds / std::max(e.wall_seconds, 1e-9)},
          {"replan_seconds", e.replan_seconds},
          {"max_tracking_error", e.max_tracking_error},
          {"max_radial_offset", e.max_radial_offset},
          {"goal_distance", e.goal_distance},
          {"steps", steps}};
}

int RunRun(const RunArgs& args) {
  const auto t_run = std::chrono::steady_clock::now();
  if (!(args.time_limit > 0 && args.time_limit <= 3600)) {
    throw UsageError(fmt::format(
        "--time-limit {}: expected 0 < seconds <= 3600", args.time_limit));
  }
  // --seed is the scenario's seed: a generated truss without a seed of its
  // own is the truss of that seed
  if (args.video && !cli::HaveFfmpeg()) {
    throw UsageError(
        "--video: ffmpeg is not installed (Debian: apt-get install ffmpeg)");
  }
  if (!(args.video_fps > 0 && args.video_fps <= 120)) {
    throw UsageError(
        fmt::format("--video-fps {}: expected 0 < fps <= 120", args.video_fps));
  }
  scenarios::Scenario sc =
      args.seed >= 0
          ? Load(args.scenario, static_cast<std::uint64_t>(args.seed))
          : Load(args.scenario);
  LimitFrames(args.frames, &sc.sensor.trajectory);
  const std::uint64_t seed = sc.seed;
  // one OMPL seed per process, before any OMPL object exists (platform-notes)
  planner::SeedOmpl(static_cast<std::uint32_t>(seed));
  scenarios::StagedOutputDir out(args.out);
  json report;
  report["scenario"] = sc.name;
  report["scenario_file"] = sc.source;
  report["seed"] = seed;
  report["model_source"] = args.model;
  report["execution_mode"] = args.open_loop ? "open loop" : "closed loop";
  json versions = Versions();
  versions["ompl"] = planner::OmplVersion();
  report["versions"] = versions;

  auto t = std::chrono::steady_clock::now();
  auto lap = [&t] {
    const auto now = std::chrono::steady_clock::now();
    const double s = std::chrono::duration<double>(now - t).count();
    t = now;
    return s;
  };
  json timings = json::object();
  json stages = json::object();

  // scene: the true truss with the robot at its start (proved to compile)
  const std::string xml = sim::BuildScene(sc.truss, sc.start);
  { const sim::World world(xml, sc.source); }
  out.WriteFile("scene.xml", xml);
  out.WriteFile("truss.json", models::TrussToJson(sc.truss));
  timings["scene"] = lap();
  fmt::print(
      "climbsim run: scenario '{}' (seed {}), planning on the {} model\n",
      sc.name, seed, args.model);
  fmt::print("  scene    {} members, {} linkers\n", sc.truss.members.size(),
             sc.truss.linkers.size());

  // the truss model the planner sees
  models::Truss model = sc.truss;
  json modelling = nullptr;
  if (args.model != "truth") {
    // scan: the sensor trajectory in the true scene, as a TUM RGB-D dataset
    sensors::ScanOptions scan_options;
    scan_options.sensor = sc.sensor;
    scan_options.seed = seed;
    scan_options.masks = true;  // for robot self-filtering in the map
    const ScanResult scan =
        WriteScan(sc, scan_options, out.staging() / "scan", "scan:");
    timings["scan"] = lap();
    stages["scan"] = {{"dataset", "scan"},
                      {"frames", scan.summary.frames},
                      {"frames_seeing_truss", scan.summary.frames_seeing_truss},
                      {"bytes", scan.bytes},
                      {"warnings", scan.summary.warnings}};
    fmt::print("  scan     {} frames in {:.2f} s ({} see the truss)\n",
               scan.summary.frames, timings["scan"].get<double>(),
               scan.summary.frames_seeing_truss);

    // map: the frames fused into one cloud (robot pixels filtered out)
    const sensors::Dataset dataset =
        sensors::ReadDataset(out.staging() / "scan");
    Progress map_progress("map:");
    const tem::MapResult map = cli::MapDataset(
        dataset, sc.modelling.mapping, true,
        [&](int done, int total) { map_progress.Update(done, total); });
    tem::WriteCloud(map.cloud, out.staging() / "cloud.pcd");
    timings["map"] = lap();
    stages["map"] = cli::MappingJson(map.summary, sc.modelling.mapping);
    stages["map"]["cloud"] = "cloud.pcd";
    fmt::print("  map      {} points in {:.2f} s\n", map.cloud.size(),
               timings["map"].get<double>());

    // model: initial modelling and TEM, evaluated against the truth
    fs::create_directories(out.staging() / "model");
    cli::Modelled modelled;
    const json model_report = cli::ModelCloud(
        map.cloud, sc.modelling, &sc.truss, out.staging() / "model",
        {{"file", "cloud.pcd"}, {"points", map.cloud.size()}}, &modelled);
    timings["model"] = lap();
    const bool tem = args.model == "tem";
    model.members = tem ? modelled.tem.members : modelled.initial.members;
    // TEM models members only: the linkers are measured at their ends, in
    // the cloud without its planes
    model.linkers = tem::ModelLinkers(modelled.initial.cloud, model.members);
    const std::optional<double> ground = GroundFromPlanes(modelled.initial);
    model.ground_height = ground.value_or(sc.truss.ground_height);
    modelling =
        EvaluationSummary(tem ? *modelled.tem_eval : *modelled.initial_eval);
    modelling["ground_height"] = model.ground_height;
    modelling["ground_from"] = ground ? "the lowest horizontal plane removed"
                                      : "the true truss (no plane found)";
    stages["model"] = {{"dir", "model"},
                       {"initial", EvaluationSummary(*modelled.initial_eval)},
                       {"tem", EvaluationSummary(*modelled.tem_eval)},
                       {"timings", model_report["timings"]}};
    fmt::print("{}", cli::ModelSummary(modelled));
  }
  out.WriteFile("model_truss.json", models::TrussToJson(model));

  // plan on the model, execute on the truth
  scenarios::ClimbOptions options;
  options.planner.seed = seed;
  options.planner.time_limit = args.time_limit;
  options.closed_loop = !args.open_loop;
  // --video: the execution rendered, the model drawn over the true truss
  std::optional<cli::VideoWriter> video;
  if (args.video) {
    cli::VideoOptions vo;
    vo.fps = args.video_fps;
    video.emplace(out.staging() / "climb.mp4", vo);
    if (args.model != "truth") options.scene.overlay = model.members;
    options.execution.on_frame = cli::VideoFrames(sc.truss, &*video);
    options.execution.frame_period = 1.0 / args.video_fps;
  }
  CheckInterrupted();
  const scenarios::ClimbResult climb = scenarios::Climb(
      sc.truss, model, sc.start, sc.goal.point, sc.goal.tolerance, {}, options);
  json video_report = nullptr;
  if (video && video->frames() > 0) {
    video->Finish();
    video_report = {{"file", "climb.mp4"},
                    {"frames", video->frames()},
                    {"fps", args.video_fps},
                    {"overlay", args.model != "truth"
                                    ? "the " + args.model + " model, light blue"
                                    : "none (the model is the truth)"}};
  }
  video.reset();  // no frames (no plan): nothing is written
  timings["plan"] = climb.plan_seconds;
  timings["execute"] = climb.execute_seconds;
  t = std::chrono::steady_clock::now();

  json plan = json::parse(planner::PlanToJson(climb.plan));
  plan["model_source"] = args.model;
  plan["start_match"] = {{"found", climb.start.found},
                         {"reason", climb.start.reason},
                         {"member", climb.start.placement.member},
                         {"s", climb.start.placement.s},
                         {"angle", climb.start.placement.angle},
                         {"offset", climb.start.offset},
                         {"axis_angle", climb.start.angle}};
  out.WriteFile("plan.json", plan.dump(2) + "\n");
  const auto& st = climb.plan.statistics;
  report["plan"] = {
      {"found", climb.plan.found},        {"reason", climb.plan.reason},
      {"steps", climb.plan.steps.size()}, {"grasps", climb.plan.grasps.size()},
      {"seconds", climb.plan_seconds},    {"ompl_calls", st.ompl_calls},
      {"graph_nodes", st.graph_nodes},    {"graph_edges", st.graph_edges},
      {"edges_failed", st.edges_failed},  {"file", "plan.json"}};
  report["execution"] =
      climb.execution ? ExecutionJson(*climb.execution) : json(nullptr);
  report["modelling"] = modelling;
  report["outcome"] = climb.outcome;
  report["failure_reason"] = climb.reason;
  report["failure"] =
      climb.outcome == "success"
          ? json(nullptr)
          : json{{"kind", climb.failure_kind},
                 {"step", climb.failed_step > 0 ? json(climb.failed_step)
                                                : json(nullptr)},
                 {"member", climb.failure_member.empty()
                                ? json(nullptr)
                                : json(climb.failure_member)},
                 {"reason", climb.reason}};
  report["stages"] = stages;
  report["video"] = video_report;
  timings["total"] =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_run)
          .count();
  report["timings"] = timings;
  out.WriteFile("report.json", Dump(report));
  out.Commit();

  if (climb.plan.found) {
    fmt::print(
        "  plan     {} steps over {} grasps in {:.2f} s ({} OMPL calls)\n",
        climb.plan.steps.size(), climb.plan.grasps.size(), climb.plan_seconds,
        st.ompl_calls);
  }
  if (climb.execution) {
    const sim::ExecutionResult& e = *climb.execution;
    fmt::print(
        "  execute  {} of {} steps, {:.1f} s simulated in {:.2f} s ({:.0f}x "
        "real time), grasps within {:.1f} mm of the axis\n",
        e.steps.size(), climb.plan.steps.size(), e.simulated_seconds,
        e.wall_seconds, e.simulated_seconds / std::max(e.wall_seconds, 1e-9),
        e.max_radial_offset * 1e3);
  }
  if (climb.outcome == "success") {
    fmt::print("outcome: success (the goal reached in {} steps)\n",
               climb.plan.steps.size());
  } else {
    fmt::print("outcome: failure: {}\n", climb.reason);
  }
  if (video_report.is_object()) {
    fmt::print("video: {} ({} frames)\n",
               (out.final_dir() / "climb.mp4").string(),
               video_report["frames"].get<int>());
  }
  fmt::print("report: {}\n", (out.final_dir() / "report.json").string());
  return 0;
}

}  // namespace
}  // namespace climb

int main(int argc, char** argv) {
  using namespace climb;
  // logs go to stderr; stdout carries the summary
  spdlog::set_default_logger(spdlog::stderr_color_st("climbsim"));
  spdlog::set_pattern("[%H:%M:%S.%e] %^%l%$ %v");

  CLI::App app{
      "climbsim: a simulation-in-the-loop testbed for biped climbing robots "
      "(Climbot-5D) on trusses.\nScenarios are YAML files (see "
      "scenarios/README.md) or "
      "the names of shipped ones (exp1, exp2, ladder, scaffold_bay, random)."};
  app.set_version_flag("--version", CLIMBSIM_VERSION);
  app.require_subcommand(1);
  bool verbose = false;
  app.add_flag("-v,--verbose", verbose, "log debug messages to stderr");

  SceneArgs scene_args;
  CLI::App* scene = app.add_subcommand(
      "scene",
      "write the MJCF of the true scene (truss + Climbot at its start grasp) "
      "and "
      "the ground-truth truss.json; loads in mujoco-simulate / mujoco-compile");
  scene
      ->add_option("scenario", scene_args.scenario,
                   "scenario file or shipped scenario name")
      ->capture_default_str();
  scene
      ->add_option("--out", scene_args.out,
                   "output directory (scene.xml, truss.json)")
      ->required();

  DatasetArgs dataset_args;
  CLI::App* dataset =
      app.add_subcommand("dataset",
                         "render the scenario's sensor trajectory into a TUM "
                         "RGB-D dataset (depth/, "
                         "depth.txt, groundtruth.txt, intrinsics.json, "
                         "truss.json, meta.json; rgb/ and "
                         "mask/ on request)");
  dataset
      ->add_option("scenario", dataset_args.scenario,
                   "scenario file or shipped scenario name")
      ->capture_default_str();
  dataset->add_option("--out", dataset_args.out, "output directory")
      ->required();
  dataset
      ->add_option("--frames", dataset_args.frames,
                   "number of frames (default: the scenario's trajectory)")
      ->check(IntegerIn(1, 100000, "1..100000 frames"));
  dataset->add_flag("--rgb", dataset_args.rgb,
                    "also write RGB images (rgb/, rgb.txt)");
  dataset->add_flag("--masks", dataset_args.masks,
                    "also write 16-bit instance masks (mask/, mask.txt; legend "
                    "in meta.json)");
  dataset
      ->add_option("--noise", dataset_args.noise,
                   "depth noise: none (exact depth) or kinect2 (default: the "
                   "scenario's)")
      ->check(CLI::IsMember({"none", "kinect2"}));
  dataset
      ->add_option("--seed", dataset_args.seed,
                   "the scenario's seed, as for `run`: the noise's, and the "
                   "truss's for a generator without a seed of its own "
                   "(default: the scenario's seed)")
      ->check(IntegerIn(0, std::numeric_limits<long long>::max(),
                        "a non-negative integer"));

  RunArgs run_args;
  CLI::App* run = app.add_subcommand(
      "run",
      "the whole loop, headless: scan the true truss, map, model (initial + "
      "TEM), plan on the chosen model, execute the plan in MuJoCo against the "
      "TRUE truss; writes report.json (outcome, failure reason, modelling "
      "errors, plan statistics, timings), plan.json, model_truss.json, the "
      "scan, the cloud and the model. A failed climb exits 0");
  run->add_option("scenario", run_args.scenario,
                  "scenario file or shipped scenario name")
      ->capture_default_str();
  run->add_option("--out", run_args.out, "output directory")
      ->capture_default_str();
  run->add_option("--model", run_args.model,
                  "truss model the planner sees: truth (no scan), initial "
                  "(RANSAC cylinders) or tem (completed members)")
      ->check(CLI::IsMember({"truth", "initial", "tem"}))
      ->capture_default_str();
  run->add_option("--seed", run_args.seed,
                  "run seed: sensor noise, odometry, OMPL (default: the "
                  "scenario's seed)")
      ->check(IntegerIn(0, std::numeric_limits<std::uint32_t>::max(),
                        "an integer in 0..4294967295"));
  run->add_option("--frames", run_args.frames,
                  "scan only the first N frames of the sensor trajectory "
                  "(default: all)")
      ->check(IntegerIn(1, 100000, "1..100000 frames"));
  run->add_flag("--video", run_args.video,
                "render the execution to DIR/climb.mp4 (ffmpeg), the "
                "modelled members drawn translucent over the true truss");
  run->add_option("--video-fps", run_args.video_fps,
                  "video frames per simulated second")
      ->capture_default_str();
  run->add_flag("--open-loop", run_args.open_loop,
                "execute the plan as planned (default: each step re-planned "
                "on the model from the measured joints just before it runs)");
  run->add_option("--time-limit", run_args.time_limit,
                  "wall-clock safety limit of the planner's search (its "
                  "deterministic budget of validity checks ends it first)")
      ->capture_default_str();

  cli::MapArgs map_args;
  CLI::App* map = app.add_subcommand(
      "map",
      "fuse a TUM RGB-D dataset (ours or a real one with intrinsics.json) "
      "into one point cloud: back-projection, voxel grid, outlier removal, "
      "optional drifting odometry + ICP");
  cli::AddMapOptions(map, &map_args);
  cli::ModelArgs model_args;
  CLI::App* model = app.add_subcommand(
      "model",
      "truss modelling of a PCD/PLY cloud: initial modelling (planes, RANSAC "
      "cylinders) and TEM (sliding boxes, gap endpoints, merging); --truth "
      "adds the error report and figures");
  cli::AddModelOptions(model, &model_args);
  cli::PlanArgs plan_args;
  CLI::App* plan = cli::AddPlanCommand(app, &plan_args);
  cli::EvalArgs eval_args;
  CLI::App* eval = cli::AddEvalCommand(app, &eval_args);
  cli::ReportArgs report_args;
  CLI::App* report = cli::AddReportCommand(app, &report_args);

  // an unknown subcommand would otherwise read as "a subcommand is required"
  if (argc > 1 && argv[1][0] != '-') {
    const std::string first = argv[1];
    bool known = false;
    for (const CLI::App* sub : app.get_subcommands({}))
      known |= sub->get_name() == first;
    if (!known) {
      fmt::print(stderr,
                 "error: unknown subcommand '{}'; expected one of: scene, "
                 "dataset, map, model, plan, run, eval, report\n",
                 first);
      return kExitBadInput;
    }
  }
  for (int sig : {SIGINT, SIGTERM}) std::signal(sig, OnSignal);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : kExitBadInput;
  }
  if (verbose) spdlog::set_level(spdlog::level::debug);

  try {
    if (scene->parsed()) return RunScene(scene_args);
    if (run->parsed()) return RunRun(run_args);
    if (dataset->parsed()) return RunDataset(dataset_args);
    if (map->parsed()) {
      Progress progress("map:");
      return cli::RunMap(
          map_args, [&](int done, int total) { progress.Update(done, total); });
    }
    if (model->parsed()) return cli::RunModel(model_args);
    if (plan->parsed()) return cli::RunPlan(plan_args);
    if (eval->parsed()) return cli::RunEval(eval_args);
    if (report->parsed()) return cli::RunReport(report_args);
  } catch (const Interrupted& i) {
    fmt::print(stderr,
               "\ninterrupted by signal {}: nothing was written under the "
               "output name\n",
               i.signal);
    return 128 + i.signal;
  } catch (const std::exception& e) {
    // what the user can fix exits 2; anything else is our bug
    if (IsBadInput(e)) {
      fmt::print(stderr, "error: {}\n", e.what());
      return kExitBadInput;
    }
    fmt::print(stderr, "internal error: {}\n", e.what());
    return 1;
  }
  return 1;
}
