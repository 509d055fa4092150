// climbsim model: truss modelling of any PCD/PLY cloud, with the error
// report against a ground truth on request.

#include <fmt/format.h>

#include <memory>
#include <optional>

#include "command.h"
#include "common.h"
#include "models/truss.h"
#include "scenarios/output_dir.h"
#include "scenarios/stages.h"

namespace climb::cli {
namespace {

struct ModelArgs {
  std::string cloud;
  std::string out;
  std::string truth;   // truss.json
  std::string config;  // tem.yaml
};

int RunModel(const ModelArgs& a) {
  scenarios::ModellingConfig config;
  if (!a.config.empty()) config = scenarios::LoadModellingConfig(a.config);
  std::optional<models::Truss> truth;
  if (!a.truth.empty()) truth = models::ReadTrussFile(a.truth);
  tem::CloudReadInfo info;
  const tem::PointCloud cloud = ReadCloudAndWarn(a.cloud, &info);
  scenarios::StagedOutputDir out(a.out);
  const scenarios::Modelled m =
      scenarios::ModelCloud(cloud, config, truth ? &*truth : nullptr);
  scenarios::WriteModelOutputs(
      out.staging(), m, config,
      {a.cloud, cloud.size(), info.points_in_file, info.dropped_nonfinite});
  out.Commit();
  fmt::print("model of {}: {} points", a.cloud, cloud.size());
  if (info.dropped_nonfinite > 0) {
    fmt::print(" ({} NaN/inf points dropped)", info.dropped_nonfinite);
  }
  fmt::print("\n{}", scenarios::ModelSummary(m));
  fmt::print("wrote {}\n", out.final_dir().string());
  return 0;
}

}  // namespace

Command AddModel(CLI::App& app) {
  auto a = std::make_shared<ModelArgs>();
  CLI::App* model = app.add_subcommand(
      "model",
      "truss modelling of a PCD/PLY cloud: initial modelling (planes, RANSAC "
      "cylinders) and TEM (sliding boxes, gap endpoints, merging); --truth "
      "adds the error report and figures");
  model->add_option("cloud", a->cloud, "point cloud, .pcd or .ply, in metres")
      ->required();
  model->add_option("--out", a->out, "output folder")->required();
  model->add_option(
      "--truth", a->truth,
      "ground-truth truss.json: adds the error report and figures");
  model->add_option("--config", a->config,
                    "modelling config (YAML with initial:, tem:, evaluation:)");
  return {model, [a] { return RunModel(*a); }};
}

}  // namespace climb::cli
