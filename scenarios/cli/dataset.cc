// climbsim dataset: a scenario's sensor trajectory rendered into a TUM
// RGB-D dataset.

#include <fmt/format.h>

#include <limits>
#include <memory>

#include "command.h"
#include "common.h"
#include "scenarios/output_dir.h"
#include "scenarios/stages.h"

namespace climb::cli {
namespace {

struct DatasetArgs {
  std::string scenario = kDefaultScenario;
  std::string out;
  int frames = -1;  // default: the scenario's
  bool rgb = false;
  bool masks = true;
  std::string noise;  // default: the scenario's
  long long seed = -1;
};

void AddOptions(CLI::App* dataset, DatasetArgs* args) {
  dataset
      ->add_option("scenario", args->scenario,
                   "scenario file or shipped scenario name")
      ->capture_default_str();
  dataset->add_option("--out", args->out, "output directory")->required();
  dataset
      ->add_option("--frames", args->frames,
                   "number of frames (default: the scenario's trajectory)")
      ->check(IntegerIn(1, 100000, "1..100000 frames"));
  dataset->add_flag("--rgb", args->rgb,
                    "also write RGB images (rgb/, rgb.txt)");
  dataset->add_flag("--masks,!--no-masks", args->masks,
                    "write 16-bit instance masks (mask/, mask.txt; legend in "
                    "meta.json; the default): `map` drops the robot's pixels "
                    "by them. --no-masks leaves them out");
  dataset
      ->add_option("--noise", args->noise,
                   "depth noise: none (exact depth) or kinect2 (default: the "
                   "scenario's)")
      ->check(CLI::IsMember({"none", "kinect2"}));
  dataset
      ->add_option("--seed", args->seed,
                   "the scenario's seed, as for `run`: the noise's, and the "
                   "truss's for a generator without a seed of its own "
                   "(default: the scenario's seed)")
      ->check(IntegerIn(0, std::numeric_limits<long long>::max(),
                        "a non-negative integer"));
}

void PrintDataset(const scenarios::Scenario& sc,
                  const sensors::ScanOptions& scan,
                  const scenarios::ScanOutcome& result) {
  const sensors::ScanSummary& summary = result.summary;
  const models::CameraIntrinsics& K = result.K;
  const auto& n = scan.sensor.noise;
  const double seconds = summary.wall_seconds;
  fmt::print(
      "dataset of '{}': {} frames ({}x{}, {} trajectory, noise {}) in {:.2f} "
      "s, {:.1f} frames/s, {:.1f} MB written\n",
      sc.name, summary.frames, K.width, K.height, scan.sensor.trajectory.type,
      n.enabled ? n.model : "none", seconds,
      summary.frames / std::max(seconds, 1e-9), result.bytes / 1e6);
  fmt::print("  time: render {:.2f} s, noise {:.2f} s, encode+write {:.2f} s\n",
             summary.render_seconds, summary.noise_seconds,
             summary.sink_seconds);
  fmt::print("  {} of {} frames see the truss\n", summary.frames_seeing_truss,
             summary.frames);
  for (const auto& w : summary.warnings) fmt::print("  warning: {}\n", w);
}

int RunDataset(const DatasetArgs& args) {
  // --seed is the scenario's seed, as for `run`
  const scenarios::Scenario sc =
      args.seed >= 0
          ? Load(args.scenario, static_cast<std::uint64_t>(args.seed))
          : Load(args.scenario);
  scenarios::DatasetRequest request;
  request.frames = args.frames;
  request.rgb = args.rgb;
  request.masks = args.masks;
  request.noise = args.noise;
  const sensors::ScanOptions scan = scenarios::DatasetScanOptions(sc, request);
  scenarios::StagedOutputDir out(args.out);
  Progress progress("dataset:");
  const scenarios::ScanOutcome result = scenarios::ScanToDataset(
      sc, scan, out.staging(),
      [&](int done, int total) { progress.Update(done, total); });
  out.Commit();
  PrintDataset(sc, scan, result);
  fmt::print("wrote {}\n", out.final_dir().string());
  return 0;
}

}  // namespace

Command AddDataset(CLI::App& app) {
  auto args = std::make_shared<DatasetArgs>();
  CLI::App* dataset = app.add_subcommand(
      "dataset",
      "render the scenario's sensor trajectory into a TUM RGB-D dataset "
      "(depth/, depth.txt, groundtruth.txt, intrinsics.json, truss.json, "
      "meta.json, mask/ unless --no-masks; rgb/ on request)");
  AddOptions(dataset, args.get());
  return {dataset, [args] { return RunDataset(*args); }};
}

}  // namespace climb::cli
