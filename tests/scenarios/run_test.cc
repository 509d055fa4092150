// The closed loop as a library (scenarios/run.h), without the CLI.

#include "scenarios/run.h"

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "planner/motion.h"
#include "scenarios/scenario.h"

namespace climb::scenarios {
namespace {

namespace fs = std::filesystem;

const std::string kDir = CLIMB_SOURCE_DIR "/scenarios/";

// a fresh folder for one test's run
fs::path Folder(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() /
                       fmt::format("climb_run_test_{}_{}", getpid(), name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// Records the events of a run; throws at the start of `stop_at`.
class Recorder : public RunObserver {
 public:
  explicit Recorder(std::string stop_at = "") : stop_at_(std::move(stop_at)) {}
  void OnStageStart(std::string_view stage) override {
    events.push_back("start " + std::string(stage));
    if (stage == stop_at_) throw std::runtime_error("stopped by the observer");
  }
  void OnProgress(std::string_view stage, int, int) override {
    ++progress[std::string(stage)];
  }
  void OnStageEnd(std::string_view stage, double seconds,
                  const std::string& summary) override {
    events.push_back("end " + std::string(stage));
    EXPECT_GE(seconds, 0);
    EXPECT_EQ(summary.rfind("  ", 0), 0u) << summary;
    EXPECT_EQ(summary.back(), '\n') << summary;
  }
  // execution frames every 0.5 simulated s
  double frame_period() const override { return 0.5; }
  void OnExecutionFrame(sim::World& world,
                        const sim::ExecutionFrame& frame) override {
    times.push_back(world.time());
    frames.push_back(frame);
  }
  std::vector<std::string> events;
  std::map<std::string, int> progress;
  std::vector<double> times;
  std::vector<sim::ExecutionFrame> frames;

 private:
  std::string stop_at_;
};

// The execution frames of a successful climb: one every 0.5 simulated s,
// the steps in order, the holding gripper on what the record says it
// grasped.
void ExpectFramesFollowTheClimb(const Recorder& recorder, const Scenario& sc,
                                const RunRecord& r) {
  const std::vector<sim::ExecutionFrame>& frames = recorder.frames;
  ASSERT_GE(frames.size(), 2u);
  // a frame per 0.5 s of the climb, the first at its start (±1 for the
  // last partial period)
  EXPECT_NEAR(static_cast<double>(frames.size()),
              r.execution->simulated_seconds / 0.5 + 1, 1.0);
  // the first frame: settling, holding only the start member
  EXPECT_EQ(frames.front().step, 0);
  EXPECT_EQ(frames.front().held[sc.start.gripper - 1], sc.start.member);
  EXPECT_EQ(frames.front().held[2 - sc.start.gripper], "");
  for (size_t i = 1; i < frames.size(); ++i) {
    const sim::ExecutionFrame& f = frames[i];
    EXPECT_EQ(f.steps, r.plan->steps);
    EXPECT_GE(f.step, frames[i - 1].step);
    // frames are taken at the first physics step due: a step (a few ms)
    // late at most
    EXPECT_NEAR(recorder.times[i] - recorder.times[i - 1], 0.5, 0.01);
    if (f.step == 0) continue;
    ASSERT_TRUE(f.swing == 1 || f.swing == 2);
    EXPECT_FALSE(f.target.empty());
    // the swing gripper has let go, or (closing) holds what this step
    // grasped; the other holds what it grasped last
    const std::string& swing_holds = f.held[f.swing - 1];
    EXPECT_TRUE(swing_holds.empty() ||
                swing_holds == r.execution->steps[f.step - 1].member)
        << swing_holds;
    const int other = 3 - f.swing;
    std::string expected = sc.start.member;
    for (int k = 0; k + 1 < f.step; ++k) {
      if (r.execution->steps[k].swing_gripper == other)
        expected = r.execution->steps[k].member;
    }
    EXPECT_EQ(f.held[other - 1], expected) << "frame " << i;
  }
  EXPECT_EQ(frames.back().step, r.plan->steps);
}

TEST(RunScenario, ClimbsTheTrueLadderAndRecordsIt) {
  const Scenario sc = LoadScenario(kDir + "ladder.yaml");
  planner::SeedOmpl(static_cast<std::uint32_t>(sc.seed));
  RunOptions options;
  options.model_source = "truth";
  options.out_dir = Folder("ladder");
  Recorder recorder;
  const RunRecord r = RunScenario(sc, options, &recorder);

  EXPECT_EQ(r.outcome, "success") << r.failure_reason;
  EXPECT_EQ(r.scenario, "ladder");
  EXPECT_EQ(r.seed, sc.seed);
  EXPECT_EQ(r.execution_mode, "closed loop");
  ASSERT_TRUE(r.plan && r.execution);
  EXPECT_TRUE(r.plan->found);
  EXPECT_EQ(r.execution->steps_executed, r.plan->steps);
  EXPECT_FALSE(r.failure);
  // the truth is not scanned: no modelling, no scan stages or timings
  EXPECT_FALSE(r.modelling || r.stages.scan || r.stages.map || r.stages.model);
  EXPECT_FALSE(r.timings.scan);
  ASSERT_TRUE(r.timings.plan && r.timings.execute && r.timings.total);
  EXPECT_GE(*r.timings.total, *r.timings.plan + *r.timings.execute);
  EXPECT_EQ(r.versions.at("mujoco"), "2.2.2");
  // the run's files, and not the record: the caller writes it
  for (const char* file :
       {"scene.xml", "truss.json", "model_truss.json", "plan.json"})
    EXPECT_TRUE(fs::exists(options.out_dir / file)) << file;
  EXPECT_FALSE(fs::exists(options.out_dir / "report.json"));
  WriteRunRecord(options.out_dir, r);
  EXPECT_EQ(RunRecordToJson(
                ReadRunRecord((options.out_dir / "report.json").string())),
            RunRecordToJson(r));
  EXPECT_EQ(recorder.events,
            (std::vector<std::string>{"start scene", "end scene", "start plan",
                                      "end plan", "end execute"}));
  ExpectFramesFollowTheClimb(recorder, sc, r);
  fs::remove_all(options.out_dir);
}

TEST(RunScenario, AnObserverThatThrowsStopsTheRun) {
  const Scenario sc = LoadScenario(kDir + "exp1.yaml");
  RunOptions options;
  options.model_source = "tem";
  options.out_dir = Folder("stop");
  Recorder recorder("scan");
  EXPECT_THROW(RunScenario(sc, options, &recorder), std::runtime_error);
  EXPECT_EQ(recorder.events, (std::vector<std::string>{
                                 "start scene", "end scene", "start scan"}));
  // nothing after the scene was written
  EXPECT_TRUE(fs::exists(options.out_dir / "scene.xml"));
  EXPECT_FALSE(fs::exists(options.out_dir / "scan"));
  EXPECT_FALSE(fs::exists(options.out_dir / "plan.json"));
  fs::remove_all(options.out_dir);
}

TEST(RunScenario, BadOptionsAreNamed) {
  const Scenario sc = LoadScenario(kDir + "ladder.yaml");
  const auto error = [&](const RunOptions& o) -> std::string {
    try {
      RunScenario(sc, o);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  };
  RunOptions o;
  o.out_dir = Folder("bad");
  o.model_source = "oracle";
  EXPECT_EQ(error(o),
            "RunOptions.model_source = \"oracle\" is not allowed; expected "
            "one of truth, initial, tem, online");
  o.model_source = "truth";
  o.time_limit = 0;
  EXPECT_NE(error(o).find("RunOptions.time_limit"), std::string::npos);
  o.time_limit = 1;
  o.out_dir = "/nonexistent/run";
  EXPECT_NE(error(o).find("expected an existing folder"), std::string::npos);
}

}  // namespace
}  // namespace climb::scenarios
