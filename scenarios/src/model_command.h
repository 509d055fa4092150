#pragma once

// The mapping and modelling subcommands (`climbsim map`, `climbsim model`)
// and the stages of `climbsim run` that use them.

#include <CLI/CLI.hpp>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "models/truss.h"
#include "scenarios/scenario.h"
#include "sensors/dataset.h"
#include "tem/evaluation.h"
#include "tem/mapping.h"
#include "tem/modelling.h"

namespace climb::cli {

/// Called after each frame: (frames done, frames in all).
using ProgressFn = std::function<void(int, int)>;

struct MapArgs {
  std::string dataset;
  std::string out;
  std::string poses;  // default: the config's (truth)
  bool icp{false};
  double leaf{-1};     // default: the config's (5 mm)
  long long seed{-1};  // default: the config's
  std::string config;  // a modelling config (tem.yaml)
  bool keep_robot{false};
};
void AddMapOptions(CLI::App* app, MapArgs* args);
int RunMap(const MapArgs& args, const ProgressFn& progress);

struct ModelArgs {
  std::string cloud;
  std::string out;
  std::string truth;   // truss.json
  std::string config;  // tem.yaml
};
void AddModelOptions(CLI::App* app, ModelArgs* args);
int RunModel(const ModelArgs& args);

/// Fuses every frame of `dataset` (which needs a pose for each frame);
/// with `remove_robot`, pixels that a frame's mask labels as robot are
/// dropped first. Throws UsageError when a frame has no pose.
tem::MapResult MapDataset(const sensors::Dataset& dataset,
                          const tem::MappingOptions& options, bool remove_robot,
                          const ProgressFn& progress);
nlohmann::json MappingJson(const tem::MappingSummary& summary,
                           const tem::MappingOptions& options);

/// The modelling stage's results.
struct Modelled {
  tem::InitialResult initial;
  tem::TemResult tem;
  std::optional<tem::Evaluation> initial_eval;
  std::optional<tem::Evaluation> tem_eval;
};

/// Initial modelling, TEM and (with `truth`) the evaluation of both; writes
/// initial.json, members.json, report.json, metrics.csv and (with truth)
/// figures/*.png into `dir`. `cloud_info` goes into the report. Returns the
/// report (also written).
nlohmann::json ModelCloud(const tem::PointCloud& cloud,
                          const scenarios::ModellingConfig& config,
                          const models::Truss* truth,
                          const std::filesystem::path& dir,
                          const nlohmann::json& cloud_info, Modelled* out);

/// One line per stage for the summary on stdout.
std::string ModelSummary(const Modelled& m);

}  // namespace climb::cli
