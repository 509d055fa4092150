#include "convert.h"

#include <fmt/format.h>
#include <pybind11/stl.h>

#include <cmath>

#include "scenario_handle.h"

namespace climb::python {

py::object FromJson(const std::string& text) {
  return py::module_::import("json").attr("loads")(text);
}

std::string ToJson(const py::handle& value, const char* argument) {
  try {
    return py::module_::import("json")
        .attr("dumps")(value, py::arg("indent") = 2,
                       py::arg("allow_nan") = false)
        .cast<std::string>();
  } catch (py::error_already_set& e) {
    throw py::value_error(fmt::format(
        "{}: cannot be written as JSON ({}): use dicts, lists, strings and "
        "finite numbers",
        argument, e.what()));
  }
}

std::optional<std::uint64_t> SeedArg(const py::object& seed) {
  if (seed.is_none()) return std::nullopt;
  const long long v = seed.cast<long long>();
  if (v < 0 || v > 4294967295LL) {
    throw py::value_error(
        fmt::format("seed {}: expected an integer in 0..4294967295", v));
  }
  return static_cast<std::uint64_t>(v);
}

scenarios::Scenario ScenarioArg(const py::handle& scenario,
                                const py::object& seed) {
  if (py::isinstance<ScenarioHandle>(scenario))
    return scenario.cast<const ScenarioHandle&>().Reseeded(SeedArg(seed));
  return ScenarioHandle::Load(scenario, SeedArg(seed)).value;
}

models::Truss TrussArg(const py::handle& truss, const char* argument,
                       std::string* label) {
  std::string name;
  models::Truss t;
  if (py::isinstance<models::Truss>(truss)) {
    t = truss.cast<models::Truss>();
    name = "(a Truss from Python)";
  } else if (py::isinstance<py::dict>(truss)) {
    t = models::TrussFromJson(ToJson(truss, argument), "<dict>");
    name = "(a dict from Python)";
  } else if (py::isinstance<py::str>(truss) ||
             py::hasattr(truss, "__fspath__")) {
    name = py::str(truss).cast<std::string>();
    t = models::ReadTrussFile(name);
  } else {
    throw py::value_error(fmt::format(
        "{}: expected a climbsim.Truss, a dict of the truss.json schema or a "
        "path, got {}",
        argument, py::str(py::type::of(truss)).cast<std::string>()));
  }
  if (label) *label = name;
  return t;
}

scenarios::ModellingConfig ConfigArg(const py::handle& config) {
  if (config.is_none()) return {};
  if (!py::isinstance<py::dict>(config)) {
    throw py::value_error(
        "config: expected None or a dict with the sections of a --config "
        "file (mapping, initial, tem, evaluation)");
  }
  return scenarios::ParseModellingConfig(ToJson(config, "config"),
                                         "<config dict>");
}

tem::PointCloud CloudArg(const py::handle& cloud, const char* argument) {
  py::array_t<double, py::array::c_style | py::array::forcecast> a;
  try {
    a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(
        cloud);
  } catch (py::error_already_set&) {
  }
  if (!a || a.ndim() != 2 || a.shape(1) != 3) {
    const std::string shape =
        a ? py::str(py::tuple(py::cast(std::vector<py::ssize_t>(
                        a.shape(), a.shape() + a.ndim()))))
                .cast<std::string>()
          : "not a numeric array";
    throw py::value_error(
        fmt::format("{}: expected an N×3 array of x, y, z in metres, got {}",
                    argument, shape));
  }
  tem::PointCloud out;
  out.points.reserve(static_cast<size_t>(a.shape(0)));
  const auto v = a.unchecked<2>();
  for (py::ssize_t i = 0; i < v.shape(0); ++i) {
    const Eigen::Vector3d p(v(i, 0), v(i, 1), v(i, 2));
    const Eigen::Vector3f q = p.cast<float>();
    if (!q.allFinite()) {
      throw py::value_error(fmt::format(
          "{}: row {} is ({}, {}, {}), not finite in float: drop such rows "
          "first, e.g. {}[np.isfinite({}).all(axis=1)]",
          argument, i, p.x(), p.y(), p.z(), argument, argument));
    }
    out.points.push_back(q);
  }
  return out;
}

py::array_t<float> CloudArray(const tem::PointCloud& cloud) {
  py::array_t<float> a(
      {static_cast<py::ssize_t>(cloud.size()), static_cast<py::ssize_t>(3)});
  auto m = a.mutable_unchecked<2>();
  for (size_t i = 0; i < cloud.size(); ++i)
    for (int k = 0; k < 3; ++k) m(i, k) = cloud.points[i][k];
  return a;
}

namespace {

// a copy of an image buffer of `channels` values per pixel
template <typename T>
py::array_t<T> ImageArray(const std::vector<T>& data, int width, int height,
                          int channels) {
  std::vector<py::ssize_t> shape{height, width};
  if (channels > 1) shape.push_back(channels);
  py::array_t<T> a(shape);
  std::copy(data.begin(), data.end(), a.mutable_data());
  return a;
}

}  // namespace

py::array_t<float> DepthArray(const models::DepthImage& d) {
  return ImageArray(d.depth, d.width, d.height, 1);
}

py::array_t<std::uint16_t> LabelArray(const models::LabelImage& l) {
  return ImageArray(l.label, l.width, l.height, 1);
}

py::array_t<std::uint8_t> RgbArray(const models::RgbImage& c) {
  return ImageArray(c.rgb, c.width, c.height, 3);
}

Eigen::Matrix4d PoseMatrix(const Eigen::Isometry3d& X) { return X.matrix(); }

Progress ProgressArg(const py::object& callback) {
  // shared, so that copies of the function made on other threads release
  // the Python object under the GIL only once
  auto held =
      std::shared_ptr<py::object>(new py::object(callback), [](py::object* o) {
        py::gil_scoped_acquire gil;
        delete o;
      });
  return [held](std::string_view stage, int done, int total) {
    py::gil_scoped_acquire gil;
    if (PyErr_CheckSignals() != 0) throw py::error_already_set();
    if (!held->is_none()) (*held)(std::string(stage), done, total);
  };
}

}  // namespace climb::python
