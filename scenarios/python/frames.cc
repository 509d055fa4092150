// Frames and clouds from Python: a scan as an iterator of numpy frames,
// datasets written as `climbsim dataset` writes them, datasets mapped into
// clouds as `climbsim map` maps them.

#include <fmt/format.h>
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include <condition_variable>
#include <deque>
#include <exception>
#include <mutex>
#include <thread>

#include "bindings.h"
#include "convert.h"
#include "scenarios/output_dir.h"
#include "scenarios/run_record.h"
#include "scenarios/stages.h"
#include "sensors/scan.h"

namespace climb::python {
namespace {

// A frame of a scan or a dataset, as Python sees it.
struct Frame {
  int index{0};
  double timestamp{0};
  models::DepthImage depth;
  std::optional<models::LabelImage> mask;
  std::optional<models::RgbImage> rgb;
  std::optional<Eigen::Isometry3d> X_WO;  // none: the dataset has no pose

  static Frame Of(sensors::ScanFrame&& f) {
    return {f.index,           f.timestamp,      std::move(f.depth),
            std::move(f.mask), std::move(f.rgb), f.X_WO};
  }
};

// frame i of a dataset, its images loaded
Frame LoadFrame(const sensors::Dataset& d, py::ssize_t i) {
  const py::ssize_t n = static_cast<py::ssize_t>(d.frames.size());
  if (i < 0) i += n;
  if (i < 0 || i >= n) {
    throw py::index_error(fmt::format("frame {}: the dataset {} has {} frames",
                                      i, d.dir.string(), n));
  }
  const sensors::DatasetFrame& f = d.frames[static_cast<size_t>(i)];
  Frame out;
  out.index = static_cast<int>(i);
  out.timestamp = f.timestamp;
  out.depth = d.LoadDepth(static_cast<size_t>(i));
  if (!f.mask_file.empty()) out.mask = d.LoadMask(static_cast<size_t>(i));
  if (!f.rgb_file.empty()) out.rgb = d.LoadRgb(static_cast<size_t>(i));
  out.X_WO = f.X_WO;
  return out;
}

// Thrown by the stream's sink when its iterator is closed early: it ends
// the scan.
struct Cancelled {};

// A scan running on its own thread (its scene and OpenGL context live
// there), handing frames to Python through a short queue: the scan renders
// ahead while Python works on a frame, and waits when Python falls behind.
class FrameStream {
 public:
  FrameStream(scenarios::Scenario sc, sensors::ScanOptions options) {
    sensors::ValidateCamera(options.sensor.camera);
    K_ = sensors::Intrinsics(options.sensor.camera);
    const auto& t = options.sensor.trajectory;
    frames_ = t.type == "poses" ? static_cast<int>(t.poses.size()) : t.frames;
    thread_ = std::thread(
        [this, sc = std::move(sc), options] { Produce(sc, options); });
  }
  ~FrameStream() { Close(); }
  FrameStream(const FrameStream&) = delete;
  FrameStream& operator=(const FrameStream&) = delete;

  // The next frame, none after the last; rethrows what ended the scan.
  std::optional<sensors::ScanFrame> Next() {
    std::unique_lock<std::mutex> lock(m_);
    cv_.wait(lock, [&] { return !queue_.empty() || done_; });
    if (!queue_.empty()) {
      sensors::ScanFrame f = std::move(queue_.front());
      queue_.pop_front();
      cv_.notify_all();
      return f;
    }
    if (error_) std::rethrow_exception(std::exchange(error_, nullptr));
    return std::nullopt;
  }

  // Stops the scan (frames not taken are dropped) and waits for it.
  void Close() {
    {
      std::lock_guard<std::mutex> lock(m_);
      cancelled_ = true;
    }
    cv_.notify_all();
    if (thread_.joinable()) thread_.join();
    std::lock_guard<std::mutex> lock(m_);
    queue_.clear();  // rendered ahead, never taken
  }

  int frames() const { return frames_; }
  const models::CameraIntrinsics& K() const { return K_; }

 private:
  static constexpr size_t kAhead = 2;  // frames rendered ahead of Python

  void Produce(const scenarios::Scenario& sc,
               const sensors::ScanOptions& options) {
    try {
      scenarios::ScanScenario(sc, options,
                              [this](const sensors::ScanFrame& f) {
                                std::unique_lock<std::mutex> lock(m_);
                                cv_.wait(lock, [&] {
                                  return queue_.size() < kAhead || cancelled_;
                                });
                                if (cancelled_) throw Cancelled{};
                                queue_.push_back(f);
                                cv_.notify_all();
                              },
                              {});
    } catch (const Cancelled&) {
    } catch (...) {
      std::lock_guard<std::mutex> lock(m_);
      error_ = std::current_exception();
    }
    std::lock_guard<std::mutex> lock(m_);
    done_ = true;
    cv_.notify_all();
  }

  models::CameraIntrinsics K_;
  int frames_{0};
  std::mutex m_;
  std::condition_variable cv_;
  std::deque<sensors::ScanFrame> queue_;
  bool done_{false}, cancelled_{false};
  std::exception_ptr error_;
  std::thread thread_;  // last: it starts once the rest exists
};

// `climbsim dataset`'s options from keyword arguments
scenarios::DatasetRequest Request(const py::object& frames, bool rgb,
                                  bool masks, const std::string& noise) {
  scenarios::DatasetRequest r;
  r.frames = frames.is_none() ? -1 : frames.cast<int>();
  r.rgb = rgb;
  r.masks = masks;
  r.noise = noise;
  r.frames_option = "frames";
  return r;
}

std::unique_ptr<FrameStream> StartScan(const py::handle& scenario,
                                       const py::object& seed,
                                       const py::object& frames, bool rgb,
                                       bool masks, const std::string& noise) {
  scenarios::Scenario sc = ScenarioArg(scenario, seed);
  const sensors::ScanOptions options =
      scenarios::DatasetScanOptions(sc, Request(frames, rgb, masks, noise));
  return std::make_unique<FrameStream>(std::move(sc), options);
}

py::object WriteDataset(const py::handle& scenario, const std::string& out,
                        const py::object& seed, const py::object& frames,
                        bool rgb, bool masks, const std::string& noise,
                        const py::object& progress) {
  const scenarios::Scenario sc = ScenarioArg(scenario, seed);
  const sensors::ScanOptions options =
      scenarios::DatasetScanOptions(sc, Request(frames, rgb, masks, noise));
  const Progress report = ProgressArg(progress);
  scenarios::StageRecords stages;
  {
    py::gil_scoped_release release;
    scenarios::StagedOutputDir dir(out);
    const scenarios::ScanOutcome outcome = scenarios::ScanToDataset(
        sc, options, dir.staging(),
        [&](int done, int total) { report("dataset", done, total); });
    dir.Commit();
    stages.scan = scenarios::ScanRecordOf(outcome, dir.final_dir().string());
  }
  return FromJson(scenarios::StageRecordsToJson(stages))["scan"];
}

// A mapped dataset: the cloud, the poses the frames were fused at, and what
// mapping did as a run record's stages.map holds it.
struct Mapped {
  tem::MapResult map;
  py::object summary;
};

Mapped MapDataset(const std::string& dataset, const py::handle& options,
                  bool keep_robot, const py::object& progress) {
  py::dict config;
  if (!options.is_none()) config["mapping"] = options;
  const tem::MappingOptions o = ConfigArg(config).mapping;
  o.Validate();
  const Progress report = ProgressArg(progress);
  Mapped m;
  {
    py::gil_scoped_release release;
    const sensors::Dataset d = scenarios::ReadMappableDataset(dataset);
    m.map = scenarios::MapDataset(d, o, !keep_robot, [&](int done, int total) {
      report("map", done, total);
    });
  }
  scenarios::StageRecords stages;
  stages.map = scenarios::MapRecordOf(m.map.summary, o, m.map.surface);
  m.summary = FromJson(scenarios::StageRecordsToJson(stages))["map"];
  return m;
}

py::array_t<double> Poses(const tem::MappingSummary& s) {
  py::array_t<double> a({static_cast<py::ssize_t>(s.poses.size()),
                         static_cast<py::ssize_t>(4),
                         static_cast<py::ssize_t>(4)});
  auto v = a.mutable_unchecked<3>();
  for (size_t i = 0; i < s.poses.size(); ++i)
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) v(i, r, c) = s.poses[i].matrix()(r, c);
  return a;
}

py::array_t<float> ReadCloud(const std::string& path) {
  tem::CloudReadInfo info;
  const tem::PointCloud cloud = tem::ReadCloud(path, &info);
  for (const std::string& w : info.warnings) {
    if (PyErr_WarnEx(PyExc_UserWarning, w.c_str(), 1) != 0)
      throw py::error_already_set();
  }
  return CloudArray(cloud);
}

void BindFrame(py::module_& m) {
  py::class_<Frame>(m, "Frame",
                    "One depth frame: depth (H×W float32, metres, 0 = no "
                    "return), mask (H×W uint16, the dataset's legend) and rgb "
                    "(H×W×3 uint8) or None, and X_WO, the 4×4 pose of the "
                    "optical frame in the world (None when a dataset has "
                    "none)")
      .def_readonly("index", &Frame::index)
      .def_readonly("timestamp", &Frame::timestamp)
      .def_property_readonly("depth",
                             [](const Frame& f) { return DepthArray(f.depth); })
      .def_property_readonly("mask",
                             [](const Frame& f) -> py::object {
                               if (!f.mask) return py::none();
                               return LabelArray(*f.mask);
                             })
      .def_property_readonly("rgb",
                             [](const Frame& f) -> py::object {
                               if (!f.rgb) return py::none();
                               return RgbArray(*f.rgb);
                             })
      .def_property_readonly("X_WO",
                             [](const Frame& f) -> py::object {
                               if (!f.X_WO) return py::none();
                               return py::cast(PoseMatrix(*f.X_WO));
                             })
      .def("__repr__", [](const Frame& f) {
        return fmt::format("<climbsim.Frame {} at t = {:.4f} s>", f.index,
                           f.timestamp);
      });
}

void BindDataset(py::module_& m) {
  using sensors::Dataset;
  py::class_<Dataset>(m, "Dataset",
                      "A TUM RGB-D dataset with intrinsics.json (ours or a "
                      "real one); dataset[i] loads frame i")
      .def("__len__", [](const Dataset& d) { return d.frames.size(); })
      .def("__getitem__", &LoadFrame, py::arg("i"))
      .def_property_readonly("dir",
                             [](const Dataset& d) { return d.dir.string(); })
      .def_readonly("intrinsics", &Dataset::K)
      .def_readonly("truth", &Dataset::truth, "truss.json, or None");
  m.def(
      "read_dataset",
      [](const std::string& dir) {
        return scenarios::ReadMappableDataset(dir);
      },
      py::arg("dir"),
      "Reads a dataset's index files (the frames load on access)");
}

void BindStream(py::module_& m) {
  py::class_<FrameStream>(m, "Scan",
                          "An iterator of a scan's frames (climbsim.Frame), "
                          "rendered ahead on a thread of its own")
      .def("__iter__", [](FrameStream& s) -> FrameStream& { return s; })
      .def("__next__",
           [](FrameStream& s) {
             std::optional<sensors::ScanFrame> f;
             {
               py::gil_scoped_release release;
               f = s.Next();
             }
             if (!f) throw py::stop_iteration();
             return Frame::Of(std::move(*f));
           })
      .def("__len__", &FrameStream::frames)
      .def("close", &FrameStream::Close,
           py::call_guard<py::gil_scoped_release>(), "stop the scan early")
      .def_property_readonly("intrinsics", &FrameStream::K);
}

void BindMapped(py::module_& m) {
  py::class_<Mapped>(m, "Map",
                     "A mapped dataset: cloud (N×3 float32, world frame, "
                     "metres), the frames' poses (F×4×4 X_WO, estimated "
                     "where mapping estimates them) at timestamps (F), and "
                     "summary, what mapping did (a run record's stages.map)")
      .def_property_readonly(
          "cloud", [](const Mapped& x) { return CloudArray(x.map.cloud); })
      .def_property_readonly(
          "poses", [](const Mapped& x) { return Poses(x.map.summary); })
      .def_property_readonly(
          "timestamps",
          [](const Mapped& x) { return x.map.summary.timestamps; })
      .def_readonly("summary", &Mapped::summary);
}

}  // namespace

void BindFrames(py::module_& m) {
  BindFrame(m);
  BindDataset(m);
  BindStream(m);
  BindMapped(m);
  m.def("scan", &StartScan, py::arg("scenario"), py::kw_only(),
        py::arg("seed") = py::none(), py::arg("frames") = py::none(),
        py::arg("rgb") = false, py::arg("masks") = true, py::arg("noise") = "",
        "The scenario's sensor trajectory rendered in its true scene, as an "
        "iterator of climbsim.Frame (the frames `climbsim dataset` writes). "
        "noise: 'none', 'kinect2' or '' for the scenario's");
  m.def("write_dataset", &WriteDataset, py::arg("scenario"), py::arg("out"),
        py::kw_only(), py::arg("seed") = py::none(),
        py::arg("frames") = py::none(), py::arg("rgb") = false,
        py::arg("masks") = true, py::arg("noise") = "",
        py::arg("progress") = py::none(),
        "Writes the scan into `out` as a TUM RGB-D dataset, as `climbsim "
        "dataset` does (the same bytes for the same seed); returns a run "
        "record's stages.scan. progress(stage, done, total) is called after "
        "each frame");
  m.def("map_dataset", &MapDataset, py::arg("dataset"), py::kw_only(),
        py::arg("options") = py::none(), py::arg("keep_robot") = false,
        py::arg("progress") = py::none(),
        "Fuses a TUM RGB-D dataset into a cloud, as `climbsim map` does. "
        "options: the keys of a config's mapping section (poses, fusion, "
        "leaf, seed, ...)");
  m.def("read_cloud", &ReadCloud, py::arg("path"),
        "A .pcd or .ply cloud as an N×3 float32 array (non-finite points "
        "dropped, with a warning when they are most of it)");
  m.def(
      "write_cloud",
      [](const py::handle& cloud, const std::string& path) {
        tem::WriteCloud(CloudArg(cloud, "cloud"), path);
      },
      py::arg("cloud"), py::arg("path"),
      "Writes an N×3 array as binary .pcd or .ply (the extension decides)");
}

}  // namespace climb::python
