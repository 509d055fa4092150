#pragma once

// What the bindings share: conversions between Python objects (dicts,
// numpy arrays, callables) and the loop's types. JSON text is the bridge
// for every file format: a dict goes through the same parser as the file,
// so it gets the same checks and messages.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <Eigen/Geometry>
#include <functional>
#include <string>
#include <string_view>

#include "models/camera.h"
#include "models/truss.h"
#include "scenarios/scenario.h"
#include "tem/point_cloud.h"

namespace climb::python {

namespace py = pybind11;

/// json.loads(text).
py::object FromJson(const std::string& text);

/// json.dumps(value, indent=2): the text a dict argument is parsed from
/// (indented, so that a parser's line numbers point at one key each).
/// Throws ValueError naming `argument` for a value JSON cannot hold.
std::string ToJson(const py::handle& value, const char* argument);

/// A seed argument: None, or an integer in 0..2^32-1 (as the CLI's --seed).
std::optional<std::uint64_t> SeedArg(const py::object& seed);

/// A scenario argument: a path, a shipped scenario's name, a dict with a
/// scenario file's content, or a Scenario; `seed` replaces its seed.
scenarios::Scenario ScenarioArg(const py::handle& scenario,
                                const py::object& seed);

/// A truss argument: a Truss, a dict of the truss.json schema or a path to
/// a truss.json. `label` receives what plan.json calls it ("" for none).
models::Truss TrussArg(const py::handle& truss, const char* argument,
                       std::string* label = nullptr);

/// A modelling config argument: None (the defaults) or a dict with the
/// sections of a `--config` file (mapping, initial, tem, evaluation).
scenarios::ModellingConfig ConfigArg(const py::handle& config);

/// An N×3 array of finite numbers as a cloud (float, as PCD stores it).
/// Throws ValueError naming `argument` for another shape or a NaN/inf.
tem::PointCloud CloudArg(const py::handle& cloud, const char* argument);

/// The cloud as an N×3 float32 array.
py::array_t<float> CloudArray(const tem::PointCloud& cloud);

/// Images as numpy arrays: depth H×W float32 (m), labels H×W uint16,
/// colour H×W×3 uint8.
py::array_t<float> DepthArray(const models::DepthImage& depth);
py::array_t<std::uint16_t> LabelArray(const models::LabelImage& labels);
py::array_t<std::uint8_t> RgbArray(const models::RgbImage& rgb);

/// A pose as a 4×4 homogeneous matrix.
Eigen::Matrix4d PoseMatrix(const Eigen::Isometry3d& X);

/// A progress callback from Python, callable from any thread while the
/// GIL is released: it takes the GIL, checks for Ctrl-C and calls
/// `callback(stage, done, total)` when there is one. A Python exception
/// (KeyboardInterrupt included) is thrown on as py::error_already_set and
/// stops the work.
using Progress = std::function<void(std::string_view, int, int)>;
Progress ProgressArg(const py::object& callback);

}  // namespace climb::python
