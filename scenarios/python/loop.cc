// The loop's stages after the scan from Python: modelling a numpy cloud,
// planning on a truss, a whole run, and run records. Each goes through the
// library function its subcommand calls, and returns what the subcommand
// writes (plan.json, report.json) as a dict.

#include <fmt/format.h>
#include <pybind11/stl.h>
#include <stdlib.h>

#include <filesystem>

#include "bindings.h"
#include "convert.h"
#include "planner/motion.h"
#include "scenarios/output_dir.h"
#include "scenarios/run.h"
#include "scenarios/run_record.h"
#include "scenarios/stages.h"

namespace climb::python {
namespace {

namespace fs = std::filesystem;

// A modelled cloud, with what made it (for its report and files).
struct Model {
  scenarios::Modelled modelled;
  scenarios::ModellingConfig config;
  scenarios::CloudInfo cloud;

  models::Truss Members(bool initial) const {
    models::Truss t;
    t.members = initial ? modelled.initial.members : modelled.tem.members;
    return t;
  }
  py::object Report() const {
    return FromJson(scenarios::ModelReportJson(modelled, config, cloud));
  }
  // `climbsim model`'s files, written into `out` the same way
  std::string Write(const std::string& out) const {
    scenarios::StagedOutputDir dir(out);
    scenarios::WriteModelOutputs(dir.staging(), modelled, config, cloud);
    dir.Commit();
    return dir.final_dir().string();
  }
};

Model ModelCloud(const py::handle& cloud, const py::handle& truth,
                 const py::handle& config, const std::string& name,
                 const py::object& progress) {
  const tem::PointCloud points = CloudArg(cloud, "cloud");
  std::optional<models::Truss> t;
  if (!truth.is_none()) t = TrussArg(truth, "truth");
  Model m;
  m.config = ConfigArg(config);
  m.cloud.file = name;
  m.cloud.points = points.size();
  const Progress report = ProgressArg(progress);
  py::gil_scoped_release release;
  m.modelled = scenarios::ModelCloud(
      points, m.config, t ? &*t : nullptr,
      [&](std::string_view stage) { report(stage, 0, 0); });
  return m;
}

py::object Plan(const py::handle& scenario, const py::handle& truss,
                const py::object& seed, double time_limit,
                long long max_checks) {
  const scenarios::Scenario sc = ScenarioArg(scenario, seed);
  std::string label = "truth";
  const models::Truss t =
      truss.is_none() ? sc.truss : TrussArg(truss, "truss", &label);
  planner::PlannerOptions options;
  options.time_limit = time_limit;
  options.max_validity_checks = max_checks;
  planner::SeedOmpl(static_cast<std::uint32_t>(sc.seed));
  planner::PlanResult result;
  {
    py::gil_scoped_release release;
    result =
        scenarios::PlanOnTruss(sc, t, options, truss.is_none() ? "" : label);
  }
  return FromJson(scenarios::PlanFileJson(result, sc, label));
}

// Stage starts and scan/map progress, to a Python callback:
// progress(stage, 0, 0) when a stage starts, (stage, done, total) after
// each frame of "scan" and "map".
class ProgressObserver : public scenarios::RunObserver {
 public:
  explicit ProgressObserver(Progress progress)
      : progress_(std::move(progress)) {}
  void OnStageStart(std::string_view stage) override { progress_(stage, 0, 0); }
  void OnProgress(std::string_view stage, int done, int total) override {
    progress_(stage, done, total);
  }

 private:
  Progress progress_;
};

// A fresh folder under the system's temporary folder, removed with it.
class TemporaryDir {
 public:
  TemporaryDir() {
    std::string name =
        (fs::temp_directory_path() / "climbsim-run-XXXXXX").string();
    if (!mkdtemp(name.data())) {
      throw std::runtime_error(
          fmt::format("cannot make a temporary folder {}", name));
    }
    path_ = name;
  }
  ~TemporaryDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

py::object Run(const py::handle& scenario, const py::object& seed,
               const std::string& model, const py::object& out,
               const py::object& frames, bool open_loop, double time_limit,
               const py::object& progress) {
  scenarios::Scenario sc = ScenarioArg(scenario, seed);
  scenarios::LimitFrames(frames.is_none() ? -1 : frames.cast<int>(),
                         &sc.sensor.trajectory, "frames");
  scenarios::RunOptions options;
  options.model_source = model;
  options.time_limit = time_limit;
  options.closed_loop = !open_loop;
  options.out_dir = ".";  // checked here, set below
  options.Validate();
  const std::optional<std::string> dir =
      out.is_none() ? std::nullopt : std::optional<std::string>(py::str(out));
  planner::SeedOmpl(static_cast<std::uint32_t>(sc.seed));
  ProgressObserver observer(ProgressArg(progress));
  scenarios::RunRecord record;
  {
    py::gil_scoped_release release;
    if (dir) {
      scenarios::StagedOutputDir staged(*dir);
      options.out_dir = staged.staging();
      record = scenarios::RunScenario(sc, options, &observer);
      scenarios::WriteRunRecord(staged.staging(), record);
      staged.Commit();
    } else {
      const TemporaryDir temporary;
      options.out_dir = temporary.path();
      record = scenarios::RunScenario(sc, options, &observer);
    }
  }
  return FromJson(scenarios::RunRecordToJson(record));
}

std::string WriteRecord(const py::handle& record, const std::string& dir) {
  const scenarios::RunRecord r =
      scenarios::ParseRunRecord(ToJson(record, "record"), "<record dict>");
  scenarios::WriteRunRecord(dir, r);
  return (fs::path(dir) / "report.json").string();
}

void BindModel(py::module_& m) {
  py::class_<Model>(m, "Model",
                    "A modelled cloud: initial (RANSAC cylinders) and members "
                    "(after TEM) as trusses, the evaluation against the truth "
                    "when one was given, and report, `climbsim model`'s "
                    "report.json without figures")
      .def_property_readonly("initial",
                             [](const Model& x) { return x.Members(true); })
      .def_property_readonly("members",
                             [](const Model& x) { return x.Members(false); })
      .def_property_readonly(
          "evaluation",
          [](const Model& x) -> py::object { return x.Report()["evaluation"]; })
      .def_property_readonly("report", &Model::Report)
      .def_property_readonly(
          "summary",
          [](const Model& x) { return scenarios::ModelSummary(x.modelled); })
      .def("write", &Model::Write, py::arg("out"),
           "Writes `climbsim model`'s files (members.json, initial.json, "
           "report.json, metrics.csv and figures with a truth) into the "
           "folder `out`; returns it");
}

}  // namespace

void BindLoop(py::module_& m) {
  BindModel(m);
  m.def("model", &ModelCloud, py::arg("cloud"), py::kw_only(),
        py::arg("truth") = py::none(), py::arg("config") = py::none(),
        py::arg("name") = "<numpy array>", py::arg("progress") = py::none(),
        "Initial modelling and TEM of an N×3 cloud (metres), as `climbsim "
        "model` does; truth (a Truss, a truss.json dict or path) adds the "
        "evaluation; config: a dict with a --config file's sections. "
        "progress(stage, 0, 0) as 'initial', 'tem' and 'evaluation' start");
  m.def("plan", &Plan, py::arg("scenario"), py::kw_only(),
        py::arg("truss") = py::none(), py::arg("seed") = py::none(),
        py::arg("time_limit") = 60.0,
        py::arg("max_checks") = planner::PlannerOptions().max_validity_checks,
        "Plans a climb from the scenario's start to its goal on `truss` (the "
        "scenario's true truss when None); returns plan.json's content. No "
        "plan is a result: found is false and reason says why");
  m.def("run", &Run, py::arg("scenario"), py::kw_only(),
        py::arg("seed") = py::none(), py::arg("model") = "tem",
        py::arg("out") = py::none(), py::arg("frames") = py::none(),
        py::arg("open_loop") = false, py::arg("time_limit") = 60.0,
        py::arg("progress") = py::none(),
        "The whole loop, as `climbsim run`: scan, map, model, plan on the "
        "model (truth, initial, tem or online), execute against the true "
        "truss. Returns the run record (report.json's content); with out, "
        "the run's files and report.json are written there. "
        "progress(stage, done, total): (stage, 0, 0) as a stage starts, "
        "then per frame of scan and map");
  m.def(
      "read_run_record",
      [](const std::string& path) {
        return FromJson(
            scenarios::RunRecordToJson(scenarios::ReadRunRecord(path)));
      },
      py::arg("path"), "A run record file (report.json, eval's runs/*.json)");
  m.def("write_run_record", &WriteRecord, py::arg("record"), py::arg("dir"),
        "Checks a run record dict and writes it to dir/report.json; returns "
        "the file's path");
}

}  // namespace climb::python
