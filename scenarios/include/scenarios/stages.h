#pragma once

// The stages of the loop before planning, as the `run` loop and the
// `dataset`, `map` and `model` subcommands share them: scan a scenario into
// a TUM RGB-D dataset, map a dataset into a cloud, model a cloud (initial
// modelling + TEM, evaluated against a truth) and write the model's files.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <string_view>

#include "models/camera.h"
#include "models/truss.h"
#include "scenarios/run_record.h"
#include "scenarios/scenario.h"
#include "sensors/dataset.h"
#include "sensors/scan.h"
#include "tem/evaluation.h"
#include "tem/mapping.h"
#include "tem/modelling.h"
#include "tem/point_cloud.h"

namespace climb::scenarios {

/// Called after each frame: (frames done, frames in all).
using ProgressFn = std::function<void(int, int)>;

/// The versions of climbsim and MuJoCo ({"climbsim": "0.1.0", "mujoco":
/// "2.2.2"}).
std::map<std::string, std::string> Versions();

struct ScanOutcome {
  sensors::ScanSummary summary;
  std::uint64_t bytes{0};  // written
  models::CameraIntrinsics K;
  std::string gl_renderer;  // the OpenGL renderer that drew the frames
};

/// What a dataset scan takes besides the scenario: the `dataset`
/// subcommand's options.
struct DatasetRequest {
  int frames{-1};  // the first N frames of the trajectory; < 0: all
  bool rgb{false};
  bool masks{true};
  /// "none" (exact depth), "kinect2", or "" for the scenario's noise
  std::string noise;
  /// how the caller names `frames` in an error ("--frames")
  std::string frames_option{"--frames"};
};

/// The scan options of a dataset of `scenario`: its sensor and seed with
/// the request's frames, images and noise. Throws UsageError for a frame
/// count LimitFrames refuses or an unknown noise name.
sensors::ScanOptions DatasetScanOptions(const Scenario& scenario,
                                        const DatasetRequest& request);

/// Renders the scenario's sensor trajectory in its true scene (the robot at
/// its start) and hands every frame to `sink` (sensors::Scan: on a worker
/// thread, in frame order). The outcome's bytes are 0. Throws
/// std::invalid_argument for a bad camera or noise model.
ScanOutcome ScanScenario(
    const Scenario& scenario, const sensors::ScanOptions& options,
    const std::function<void(const sensors::ScanFrame&)>& sink,
    const ProgressFn& progress);

/// Renders the scenario's sensor trajectory in its true scene (the robot at
/// its start) and writes it into `dir` as a TUM RGB-D dataset with its
/// meta.json (scenario, seed, camera, noise, versions, warnings). Throws
/// std::invalid_argument for a bad camera or noise model.
ScanOutcome ScanToDataset(const Scenario& scenario,
                          const sensors::ScanOptions& options,
                          const std::filesystem::path& dir,
                          const ProgressFn& progress);

/// The record of a dataset scan written into the folder `dataset`.
ScanStageRecord ScanRecordOf(const ScanOutcome& scan,
                             const std::string& dataset);

/// Reads a dataset to map (sensors::ReadDataset). Throws UsageError when
/// `dir` is not a folder or lists no frames, and DatasetError for a file
/// that cannot be read.
sensors::Dataset ReadMappableDataset(const std::filesystem::path& dir);

/// Fuses every frame of `dataset` (which needs a pose for each frame);
/// with `remove_robot`, the pixels that a frame's mask labels as robot are
/// dropped first. When the dataset has its truss.json, the result's
/// `surface` measures the cloud against it. Throws std::invalid_argument
/// naming the frame when one has no pose.
tem::MapResult MapDataset(const sensors::Dataset& dataset,
                          const tem::MappingOptions& options, bool remove_robot,
                          const ProgressFn& progress);

/// The record of a mapping run.
MapStageRecord MapRecordOf(const tem::MappingSummary& summary,
                           const tem::MappingOptions& options,
                           const std::optional<tem::SurfaceDistances>& surface);

/// Initial modelling and TEM of one cloud, evaluated against the truth
/// when one was given.
struct Modelled {
  tem::InitialResult initial;
  tem::TemResult tem;
  double tem_seconds{0};
  std::optional<tem::Evaluation> initial_eval;
  std::optional<tem::Evaluation> tem_eval;
};

/// Runs initial modelling and TEM on `cloud` and, with `truth`, evaluates
/// both; `on_stage` (when given) hears "initial", "tem" and "evaluation" as
/// each starts. Throws std::invalid_argument for bad options.
Modelled ModelCloud(const tem::PointCloud& cloud, const ModellingConfig& config,
                    const models::Truss* truth,
                    const std::function<void(std::string_view)>& on_stage = {});

/// Where the modelled cloud came from, for the model's report.json.
struct CloudInfo {
  std::string file;
  std::size_t points{0};  // modelled
  std::optional<std::size_t> points_in_file;
  std::optional<std::size_t> dropped_nonfinite;
};

/// Writes a model's files into `dir`: initial.json and members.json (the
/// truss schema), report.json (parameters, points, planes, cylinders, what
/// TEM did, timings and, with an evaluation, the errors per member) and,
/// with an evaluation, metrics.csv and per metric figures/<metric>.gp and
/// (when gnuplot is installed) figures/<metric>.png. A metric with nothing
/// to measure is null in report.json with its reason in the object's
/// null_reasons, an empty cell in metrics.csv with its reason in the row's
/// null_reasons column, and no bar in a figure. Throws models::FileError
/// when a file cannot be written.
void WriteModelOutputs(const std::filesystem::path& dir, const Modelled& m,
                       const ModellingConfig& config, const CloudInfo& cloud);

/// The model's report.json text as WriteModelOutputs writes it, but
/// without figures (its "figures" is an empty list).
std::string ModelReportJson(const Modelled& m, const ModellingConfig& config,
                            const CloudInfo& cloud);

/// The model's stage timings.
ModelTimings ModelTimingsOf(const Modelled& m);

/// One line per modelling stage, for a log, and one per evaluated model
/// (a metric without a value is "—" and its reason).
std::string ModelSummary(const Modelled& m);

/// The ratios and averages of an evaluation; one with nothing to measure
/// is empty, with the evaluation's reason in null_reasons.
ModelQuality QualityOf(const tem::Evaluation& e);

/// The height of the ground seen by the modelling: the lowest
/// near-horizontal plane it removed (none when it removed none).
std::optional<double> GroundFromPlanes(const tem::InitialResult& initial);

}  // namespace climb::scenarios
