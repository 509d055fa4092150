// The climbsim Python module: the types (trusses, intrinsics, scenarios)
// and the errors, with the rest bound by frames.cc and loop.cc.

#include "bindings.h"

#include <fmt/format.h>
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include "convert.h"
#include "models/files.h"
#include "scenario_handle.h"
#include "scenarios/run_record.h"
#include "scenarios/stages.h"
#include "sensors/dataset.h"
#include "sensors/renderer.h"
#include "sensors/scan.h"
#include "sim/world.h"

namespace climb::python {

ScenarioHandle ScenarioHandle::Load(const py::handle& scenario,
                                    std::optional<std::uint64_t> seed) {
  ScenarioHandle h;
  if (py::isinstance<py::dict>(scenario)) {
    h.text = ToJson(scenario, "scenario");
  } else if (py::isinstance<py::str>(scenario) ||
             py::hasattr(scenario, "__fspath__")) {
    h.path = scenarios::ResolveScenario(py::str(scenario).cast<std::string>());
  } else {
    throw py::value_error(fmt::format(
        "scenario: expected a path, a shipped scenario's name, a dict or a "
        "climbsim.Scenario, got {}",
        py::str(py::type::of(scenario)).cast<std::string>()));
  }
  h.value = h.Parse(seed);
  return h;
}

scenarios::Scenario ScenarioHandle::Parse(
    std::optional<std::uint64_t> seed) const {
  if (!path.empty()) return scenarios::LoadScenario(path, seed);
  return scenarios::ParseScenario(text, "<dict>", seed);
}

scenarios::Scenario ScenarioHandle::Reseeded(
    std::optional<std::uint64_t> seed) const {
  return seed ? Parse(seed) : value;
}

namespace {

// The errors of bad input, as the CLI names them (its exit code 2), with
// the same messages. ValueError subclasses: a bad value from the caller.
void BindErrors(py::module_& m) {
  auto error = py::register_exception<scenarios::ScenarioError>(
      m, "ScenarioError", PyExc_ValueError);
  error.doc() = "A bad scenario: \"file:line:column: key.path: ...\"";
  py::register_exception<scenarios::UsageError>(m, "UsageError",
                                                PyExc_ValueError);
  py::register_exception<sensors::DatasetError>(m, "DatasetError",
                                                PyExc_ValueError);
  py::register_exception<tem::CloudError>(m, "CloudError", PyExc_ValueError);
  py::register_exception<models::TrussError>(m, "TrussError", PyExc_ValueError);
  py::register_exception<scenarios::RunRecordError>(m, "RunRecordError",
                                                    PyExc_ValueError);
  py::register_exception<sim::MujocoError>(m, "MujocoError", PyExc_ValueError);
  py::register_exception<models::FileError>(m, "FileError", PyExc_OSError);
  py::register_exception<sensors::RenderError>(m, "RenderError",
                                               PyExc_RuntimeError);
}

void BindTruss(py::module_& m) {
  using models::Linker;
  using models::Member;
  using models::Truss;
  py::class_<Member>(m, "Member", "A cylinder member from a to b (metres)")
      .def_readonly("id", &Member::id)
      .def_readonly("a", &Member::a)
      .def_readonly("b", &Member::b)
      .def_readonly("radius", &Member::radius)
      .def_property_readonly("length", &Member::Length)
      .def_property_readonly("direction", &Member::Direction)
      .def("__repr__", [](const Member& x) {
        return fmt::format(
            "<climbsim.Member {} length {:.3f} m radius {:.4f} m>", x.id,
            x.Length(), x.radius);
      });
  py::class_<Linker>(m, "Linker", "A linker (box or sphere) at a node")
      .def_readonly("id", &Linker::id)
      .def_readonly("position", &Linker::position)
      .def_property_readonly("shape",
                             [](const Linker& l) { return ToString(l.shape); })
      .def_readonly("size", &Linker::size);
  py::class_<Truss>(m, "Truss",
                    "Members and linkers, the truss.json schema (metres)")
      .def_readonly("members", &Truss::members)
      .def_readonly("linkers", &Truss::linkers)
      .def_readonly("ground_height", &Truss::ground_height)
      .def("__len__", [](const Truss& t) { return t.members.size(); })
      .def("to_json", &models::TrussToJson, "the truss.json text")
      .def("to_dict",
           [](const Truss& t) { return FromJson(models::TrussToJson(t)); })
      .def_static(
          "from_dict", [](const py::dict& d) { return TrussArg(d, "truss"); },
          py::arg("truss"), "a truss from a dict of the truss.json schema")
      .def(
          "write",
          [](const Truss& t, const std::string& path) {
            models::WriteFileAtomically(path, models::TrussToJson(t));
          },
          py::arg("path"), "writes truss.json");
  m.def("read_truss", &models::ReadTrussFile, py::arg("path"),
        "a truss.json file (ground truth or a model)");
}

void BindIntrinsics(py::module_& m) {
  using models::CameraIntrinsics;
  py::class_<CameraIntrinsics>(m, "Intrinsics",
                               "Pinhole intrinsics in pixels (intrinsics.json)")
      .def_readonly("width", &CameraIntrinsics::width)
      .def_readonly("height", &CameraIntrinsics::height)
      .def_readonly("fx", &CameraIntrinsics::fx)
      .def_readonly("fy", &CameraIntrinsics::fy)
      .def_readonly("cx", &CameraIntrinsics::cx)
      .def_readonly("cy", &CameraIntrinsics::cy)
      .def_property_readonly("matrix", [](const CameraIntrinsics& K) {
        Eigen::Matrix3d k;
        k << K.fx, 0, K.cx, 0, K.fy, K.cy, 0, 0, 1;
        return k;
      });
}

void BindScenario(py::module_& m) {
  py::class_<ScenarioHandle>(m, "Scenario", "A loaded, validated scenario")
      .def_property_readonly(
          "name", [](const ScenarioHandle& h) { return h.value.name; })
      .def_property_readonly(
          "source", [](const ScenarioHandle& h) { return h.value.source; })
      .def_property_readonly(
          "seed", [](const ScenarioHandle& h) { return h.value.seed; })
      .def_property_readonly(
          "truss", [](const ScenarioHandle& h) { return h.value.truss; },
          "the true truss")
      .def_property_readonly(
          "goal", [](const ScenarioHandle& h) { return h.value.goal.point; })
      .def_property_readonly(
          "goal_tolerance",
          [](const ScenarioHandle& h) { return h.value.goal.tolerance; })
      .def_property_readonly("start",
                             [](const ScenarioHandle& h) {
                               const auto& s = h.value.start;
                               py::dict d;
                               d["member"] = s.member, d["s"] = s.s,
                               d["angle"] = s.angle;
                               d["gripper"] = s.gripper;
                               return d;
                             })
      .def_property_readonly(
          "intrinsics",
          [](const ScenarioHandle& h) {
            return sensors::Intrinsics(h.value.sensor.camera);
          })
      .def("__repr__", [](const ScenarioHandle& h) {
        return fmt::format("<climbsim.Scenario '{}' seed {} ({} members)>",
                           h.value.name, h.value.seed,
                           h.value.truss.members.size());
      });
  m.def(
      "load_scenario",
      [](const py::handle& scenario, const py::object& seed) {
        if (!py::isinstance<ScenarioHandle>(scenario))
          return ScenarioHandle::Load(scenario, SeedArg(seed));
        ScenarioHandle h = scenario.cast<ScenarioHandle>();
        h.value = h.Reseeded(SeedArg(seed));
        return h;
      },
      py::arg("scenario"), py::arg("seed") = py::none(),
      "A scenario from a path, a shipped scenario's name ('exp1') or a dict "
      "with a scenario file's content; seed replaces its seed (a generated "
      "truss without a seed of its own is the truss of that seed)");
  m.def("shipped_scenarios_dir", &scenarios::ShippedScenarioDir);
}

}  // namespace

void BindTypes(py::module_& m) {
  BindErrors(m);
  BindTruss(m);
  BindIntrinsics(m);
  BindScenario(m);
  m.def("versions", &scenarios::Versions,
        "the versions of climbsim and MuJoCo, as records hold them");
}

}  // namespace climb::python

PYBIND11_MODULE(climbsim, m) {
  m.doc() =
      "climbsim: a simulation-in-the-loop testbed for biped climbing robots "
      "in trusses. Scenarios, scans, mapping, truss modelling (TEM), "
      "planning and whole runs, with numpy arrays; the same library the "
      "climbsim CLI calls.";
  climb::python::BindTypes(m);
  climb::python::BindFrames(m);
  climb::python::BindLoop(m);
  m.attr("__version__") = climb::scenarios::Versions().at("climbsim");
}
