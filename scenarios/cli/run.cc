// climbsim run: the whole loop, headless (scenarios::RunScenario), its
// record written as report.json; --video records the execution.

#include "scenarios/run.h"

#include <fmt/format.h>

#include <limits>
#include <memory>
#include <optional>

#include "command.h"
#include "common.h"
#include "planner/motion.h"
#include "scenarios/output_dir.h"
#include "video.h"

namespace climb::cli {
namespace {

struct RunArgs {
  std::string scenario = kDefaultScenario;
  std::string out = "out/run";
  std::string model = "tem";
  long long seed = -1;
  int frames = -1;           // default: the scenario's trajectory
  double time_limit = 60.0;  // the planner's safety net (its budget is fixed)
  bool video = false;
  double video_fps = 25;
  double video_speed = 4;  // exp1's 86 s climb becomes a 22 s film
  bool open_loop = false;
};

void AddOptions(CLI::App* run, RunArgs* a) {
  run->add_option("scenario", a->scenario,
                  "scenario file or shipped scenario name")
      ->capture_default_str();
  run->add_option("--out", a->out, "output directory")->capture_default_str();
  run->add_option("--model", a->model,
                  "truss model the planner sees: truth (no scan), initial "
                  "(RANSAC cylinders), tem (completed members) or online "
                  "(tem with the member the robot holds, from its gripper)")
      ->check(CLI::IsMember(scenarios::ModelSources()))
      ->capture_default_str();
  run->add_option("--seed", a->seed,
                  "run seed: sensor noise, odometry, OMPL (default: the "
                  "scenario's seed)")
      ->check(IntegerIn(0, std::numeric_limits<std::uint32_t>::max(),
                        "an integer in 0..4294967295"));
  run->add_option("--frames", a->frames,
                  "scan only the first N frames of the sensor trajectory "
                  "(default: all)")
      ->check(IntegerIn(1, 100000, "1..100000 frames"));
  run->add_flag("--video", a->video,
                "render the execution to DIR/climb.mp4 (ffmpeg), the "
                "modelled members drawn translucent over the true truss");
  run->add_option("--video-fps", a->video_fps, "frames per second of the video")
      ->capture_default_str();
  run->add_option("--video-speed", a->video_speed,
                  "simulated seconds per second of video (1: real time)")
      ->capture_default_str();
  run->add_flag("--open-loop", a->open_loop,
                "execute the plan as planned (default: each step re-planned "
                "on the model from the measured joints just before it runs)");
  run->add_option("--time-limit", a->time_limit,
                  "wall-clock safety limit of the planner's search (its "
                  "deterministic budget of validity checks ends it first)")
      ->capture_default_str();
}

// Prints each stage's summary, shows scan and map progress, stops on
// SIGINT/SIGTERM and, with a video, renders the execution into it.
class CliObserver : public scenarios::RunObserver {
 public:
  using Frames = std::function<void(sim::World&, const sim::ExecutionFrame&)>;
  CliObserver(VideoWriter* video, Frames frames, double frame_period)
      : video_(video), frames_(std::move(frames)), period_(frame_period) {}

  void OnStageStart(std::string_view stage) override {
    CheckInterrupted();
    progress_.emplace(std::string(stage) + ":");
  }
  void OnProgress(std::string_view, int done, int total) override {
    progress_->Update(done, total);
  }
  void OnStageEnd(std::string_view, double,
                  const std::string& summary) override {
    fmt::print("{}", summary);
  }
  double frame_period() const override { return video_ ? period_ : 0; }
  void OnExecutionFrame(sim::World& world,
                        const sim::ExecutionFrame& frame) override {
    frames_(world, frame);
  }

 private:
  std::optional<Progress> progress_;
  VideoWriter* video_;
  Frames frames_;
  double period_;
};

void CheckArgs(const RunArgs& a) {
  if (!(a.time_limit > 0 && a.time_limit <= 3600)) {
    throw UsageError(fmt::format(
        "--time-limit {}: expected 0 < seconds <= 3600", a.time_limit));
  }
  if (a.video && !HaveFfmpeg()) {
    throw UsageError(
        "--video: ffmpeg is not installed (Debian: apt-get install ffmpeg)");
  }
  VideoOptions video;
  video.fps = a.video_fps;
  video.speed = a.video_speed;
  video.Validate();
}

void PrintOutcome(const scenarios::RunRecord& r,
                  const scenarios::StagedOutputDir& out) {
  if (r.outcome == "success") {
    // the steps executed: a rest planned afresh may differ from the plan
    fmt::print("outcome: success (the goal reached in {} steps)\n",
               r.execution ? r.execution->steps_executed : r.plan->steps);
  } else {
    fmt::print("outcome: failure: {}\n", r.failure_reason);
  }
  if (r.video) {
    fmt::print("video: {} ({} frames)\n",
               (out.final_dir() / r.video->file).string(), r.video->frames);
  }
  fmt::print("report: {}\n", (out.final_dir() / "report.json").string());
}

int RunRun(const RunArgs& a) {
  CheckArgs(a);
  // --seed is the scenario's seed: a generated truss without a seed of its
  // own is the truss of that seed
  scenarios::Scenario sc =
      a.seed >= 0 ? Load(a.scenario, static_cast<std::uint64_t>(a.seed))
                  : Load(a.scenario);
  LimitFrames(a.frames, &sc.sensor.trajectory);
  // one OMPL seed per process, before any OMPL object exists (platform-notes)
  planner::SeedOmpl(static_cast<std::uint32_t>(sc.seed));
  scenarios::StagedOutputDir out(a.out);
  scenarios::RunOptions options;
  options.model_source = a.model;
  options.out_dir = out.staging();
  options.time_limit = a.time_limit;
  options.closed_loop = !a.open_loop;
  options.overlay_model = a.video;
  std::optional<VideoWriter> video;
  CliObserver::Frames frames;
  if (a.video) {
    VideoOptions vo;
    vo.fps = a.video_fps;
    vo.speed = a.video_speed;
    video.emplace(out.staging() / "climb.mp4", vo);
    frames = VideoFrames(sc.truss, &*video);
  }
  CliObserver observer(video ? &*video : nullptr, frames,
                       a.video_speed / a.video_fps);
  fmt::print(
      "climbsim run: scenario '{}' (seed {}), planning on the {} model\n",
      sc.name, sc.seed, a.model);
  scenarios::RunRecord record = RunScenario(sc, options, &observer);
  if (video && video->frames() > 0) {
    video->Finish();
    record.video = scenarios::VideoRecord{
        "climb.mp4", video->frames(), a.video_fps, a.video_speed,
        a.model != "truth" ? "the " + a.model + " model, light blue"
                           : "none (the model is the truth)"};
  }
  video.reset();  // no frames (no plan): nothing is written
  scenarios::WriteRunRecord(out.staging(), record);
  out.Commit();
  PrintOutcome(record, out);
  return 0;
}

}  // namespace

Command AddRun(CLI::App& app) {
  auto args = std::make_shared<RunArgs>();
  CLI::App* run = app.add_subcommand(
      "run",
      "the whole loop, headless: scan the true truss, map, model (initial + "
      "TEM), plan on the chosen model, execute the plan in MuJoCo against the "
      "TRUE truss; writes report.json (outcome, failure reason, modelling "
      "errors, plan statistics, timings), plan.json, model_truss.json, the "
      "scan, the cloud and the model. A failed climb exits 0");
  AddOptions(run, args.get());
  return {run, [args] { return RunRun(*args); }};
}

}  // namespace climb::cli
