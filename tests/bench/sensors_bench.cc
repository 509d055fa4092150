// Depth camera benchmarks on exp2's scene at 512x424 (Kinect v2 depth):
//   (a) bare mjr_render + mjr_readPixels, depth-only, frame after frame
//   (b) the full depth pipeline as `climbsim dataset` runs it: Scan renders,
//       reads back, linearises and flips each frame, and a worker thread adds
//       the Kinect v2 noise and applies the range limits while the next
//       frame renders (the sink does nothing)
//   (c) (b) with the dataset's sink: 16-bit PNG encoding and writing a file
// BM_Compare runs the three interleaved, 30 frames each per iteration, and
// reports the ratios b/a and c/a measured in the same run (counters in the
// JSON output). BM_DepthPipelineSequential is (b) without the overlap, one
// step after the other on this thread, and BM_NoiseOnly the noise model by
// itself, with the CPU time of both its threads.
//
//   build/tests/bench/sensors_bench --benchmark_out=bench.json
//   --benchmark_out_format=json

#include <benchmark/benchmark.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>

#include "scenarios/scenario.h"
#include "sensors/dataset.h"
#include "sensors/noise.h"
#include "sensors/renderer.h"
#include "sensors/scan.h"
#include "sim/scene.h"

namespace climb {
namespace {

struct Fixture {
  scenarios::Scenario scenario;
  std::unique_ptr<sim::World> world;
  std::unique_ptr<sensors::Renderer> renderer;
  models::CameraIntrinsics K;
  std::vector<Eigen::Isometry3d> poses;
  std::filesystem::path out;

  Fixture() {
    scenario = scenarios::LoadScenario(std::string(CLIMB_SOURCE_DIR) +
                                       "/scenarios/exp2.yaml");
    world = std::make_unique<sim::World>(
        sim::BuildScene(scenario.truss, scenario.start));
    renderer = std::make_unique<sensors::Renderer>(*world);
    K = sensors::Intrinsics(scenario.sensor.camera);
    poses = sensors::TrajectoryPoses(scenario.sensor.trajectory);
    out = std::filesystem::temp_directory_path() / "climb_sensors_bench";
    std::filesystem::create_directories(out);
    // llvmpipe compiles its shaders on the first frames
    std::vector<float> raw;
    for (int i = 0; i < 10; ++i)
      renderer->RenderRawDepth(*world, poses[0], K, &raw);
  }
  const Eigen::Isometry3d& Pose(size_t i) const {
    return poses[i % poses.size()];
  }
};

Fixture& Get() {
  static Fixture f;
  return f;
}

void Bare(Fixture& f, size_t i, std::vector<float>* raw) {
  f.renderer->RenderRawDepth(*f.world, f.Pose(i), f.K, raw);
}

// (b)'s steps one after the other on this thread, buffers reused from frame
// to frame: beyond the range there is nothing to add noise to; noise may
// cross a limit, so the limits apply again after it
const models::DepthImage& Pipeline(Fixture& f, size_t i,
                                   std::vector<float>* raw) {
  static models::DepthImage clean, noisy;
  const auto& camera = f.scenario.sensor.camera;
  f.renderer->RenderRawDepth(*f.world, f.Pose(i), f.K, raw);
  f.renderer->LinearizeDepth(*raw, f.K.width, f.K.height, &clean);
  sensors::ApplyRangeLimits(&clean, camera.min_range, camera.max_range);
  sensors::ApplyNoise(clean, f.K, f.scenario.sensor.noise, 1, i, &noisy);
  sensors::ApplyRangeLimits(&noisy, camera.min_range, camera.max_range);
  return noisy;
}

// (b) without the noise model: render, read back, linearise, flip, range
void BM_DepthPipelineNoNoise(benchmark::State& state) {
  Fixture& f = Get();
  std::vector<float> raw;
  models::DepthImage clean;
  size_t i = 0;
  for (auto _ : state) {
    f.renderer->RenderRawDepth(*f.world, f.Pose(i++), f.K, &raw);
    f.renderer->LinearizeDepth(raw, f.K.width, f.K.height, &clean);
    sensors::ApplyRangeLimits(&clean, f.scenario.sensor.camera.min_range,
                              f.scenario.sensor.camera.max_range);
    benchmark::DoNotOptimize(clean.depth.data());
  }
  state.counters["fps"] = benchmark::Counter(
      static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

// the noise model and the range limits alone, on one rendered frame: what
// (b) adds to (a), with the CPU time of both of its threads
void BM_NoiseOnly(benchmark::State& state) {
  Fixture& f = Get();
  const auto& camera = f.scenario.sensor.camera;
  std::vector<float> raw;
  models::DepthImage clean, noisy;
  f.renderer->RenderRawDepth(*f.world, f.Pose(0), f.K, &raw);
  f.renderer->LinearizeDepth(raw, f.K.width, f.K.height, &clean);
  sensors::ApplyRangeLimits(&clean, camera.min_range, camera.max_range);
  std::uint64_t i = 0;
  for (auto _ : state) {
    sensors::ApplyNoise(clean, f.K, f.scenario.sensor.noise, 1, i++, &noisy);
    sensors::ApplyRangeLimits(&noisy, camera.min_range, camera.max_range);
    benchmark::DoNotOptimize(noisy.depth.data());
  }
  state.counters["fps"] = benchmark::Counter(
      static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

// a Scan over `frames` of the fixture's poses from `first` on; the sink
// writes each frame's PNG when `write`
double ScanSeconds(Fixture& f, size_t first, int frames, bool write) {
  sensors::ScanOptions options;
  options.sensor = f.scenario.sensor;
  options.sensor.trajectory.type = "poses";
  options.sensor.trajectory.poses.clear();
  for (int k = 0; k < frames; ++k)
    options.sensor.trajectory.poses.push_back(f.Pose(first + k));
  const auto t = std::chrono::steady_clock::now();
  sensors::Scan(*f.world, *f.renderer, f.scenario.truss, options,
                [&](const sensors::ScanFrame& frame) {
                  if (!write) {
                    benchmark::DoNotOptimize(frame.depth.depth.data());
                    return;
                  }
                  const std::vector<std::uint8_t> png =
                      sensors::EncodeDepthPng(frame.depth);
                  std::ofstream(f.out / "depth.png", std::ios::binary)
                      .write(reinterpret_cast<const char*>(png.data()),
                             static_cast<std::streamsize>(png.size()));
                });
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t)
      .count();
}

constexpr int kBatch = 30;  // frames per Scan

void BM_BareRenderReadback(benchmark::State& state) {
  Fixture& f = Get();
  std::vector<float> raw;
  size_t i = 0;
  for (auto _ : state) Bare(f, i++, &raw);
  state.counters["fps"] = benchmark::Counter(
      static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_DepthPipelineSequential(benchmark::State& state) {
  Fixture& f = Get();
  std::vector<float> raw;
  size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(Pipeline(f, i++, &raw));
  state.counters["fps"] = benchmark::Counter(
      static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

// one iteration = one Scan of kBatch frames
void ScanBenchmark(benchmark::State& state, bool write) {
  Fixture& f = Get();
  size_t i = 0;
  for (auto _ : state) {
    ScanSeconds(f, i, kBatch, write);
    i += kBatch;
  }
  state.counters["fps"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * kBatch,
                         benchmark::Counter::kIsRate);
}
void BM_DepthPipeline(benchmark::State& state) { ScanBenchmark(state, false); }
void BM_DepthPipelinePngWrite(benchmark::State& state) {
  ScanBenchmark(state, true);
}

// the three variants interleaved batch by batch: same scene, same poses,
// same machine load, so the ratios compare like with like
void BM_Compare(benchmark::State& state) {
  Fixture& f = Get();
  std::vector<float> raw;
  double ta = 0, tb = 0, tc = 0;
  size_t i = 0;
  using Clock = std::chrono::steady_clock;
  for (auto _ : state) {
    const auto t = Clock::now();
    for (int k = 0; k < kBatch; ++k) Bare(f, i + k, &raw);
    ta += std::chrono::duration<double>(Clock::now() - t).count();
    tb += ScanSeconds(f, i, kBatch, false);
    tc += ScanSeconds(f, i, kBatch, true);
    i += kBatch;
  }
  const double n = static_cast<double>(state.iterations()) * kBatch;
  state.counters["fps_a_bare"] = n / ta;
  state.counters["fps_b_pipeline"] = n / tb;
  state.counters["fps_c_pipeline_png"] = n / tc;
  state.counters["ratio_b_a"] = ta / tb;  // throughput of b relative to a
  state.counters["ratio_c_a"] = ta / tc;
}

BENCHMARK(BM_BareRenderReadback)
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0)
    ->UseRealTime();
BENCHMARK(BM_DepthPipelineNoNoise)
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0)
    ->UseRealTime();
BENCHMARK(BM_DepthPipelineSequential)
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0)
    ->UseRealTime();
BENCHMARK(BM_DepthPipeline)
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0)
    ->UseRealTime();
BENCHMARK(BM_NoiseOnly)
    ->Unit(benchmark::kMillisecond)
    ->MinTime(1.0)
    ->UseRealTime()
    ->MeasureProcessCPUTime();
BENCHMARK(BM_DepthPipelinePngWrite)
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0)
    ->UseRealTime();
BENCHMARK(BM_Compare)
    ->Unit(benchmark::kMillisecond)
    ->MinTime(3.0)
    ->UseRealTime();

}  // namespace
}  // namespace climb

BENCHMARK_MAIN();
