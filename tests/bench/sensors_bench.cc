// Depth camera benchmarks on exp2's scene at 512x424 (Kinect v2 depth):
//   (a) bare mjr_render + mjr_readPixels, depth-only
//   (b) the full depth pipeline: render, read back, linearise + flip,
//       Kinect v2 noise, range limits
//   (c) (b) plus 16-bit PNG encoding and writing the file
// BM_Compare runs the three interleaved in one loop and reports the ratios
// b/a and c/a measured in the same run (counters in the JSON output).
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

// (b) as Scan does it, buffers reused from frame to frame: beyond the range
// there is nothing to add noise to; noise may cross a limit, so it is applied
// again after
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

void PipelineAndWrite(Fixture& f, size_t i, std::vector<float>* raw) {
  const models::DepthImage& d = Pipeline(f, i, raw);
  const std::vector<std::uint8_t> png = sensors::EncodeDepthPng(d);
  std::ofstream(f.out / "depth.png", std::ios::binary)
      .write(reinterpret_cast<const char*>(png.data()),
             static_cast<std::streamsize>(png.size()));
}

void BM_BareRenderReadback(benchmark::State& state) {
  Fixture& f = Get();
  std::vector<float> raw;
  size_t i = 0;
  for (auto _ : state) Bare(f, i++, &raw);
  state.counters["fps"] = benchmark::Counter(
      static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_DepthPipeline(benchmark::State& state) {
  Fixture& f = Get();
  std::vector<float> raw;
  size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(Pipeline(f, i++, &raw));
  state.counters["fps"] = benchmark::Counter(
      static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_DepthPipelinePngWrite(benchmark::State& state) {
  Fixture& f = Get();
  std::vector<float> raw;
  size_t i = 0;
  for (auto _ : state) PipelineAndWrite(f, i++, &raw);
  state.counters["fps"] = benchmark::Counter(
      static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

// the three variants interleaved frame by frame: same scene, same poses,
// same machine load, so the ratios compare like with like
void BM_Compare(benchmark::State& state) {
  Fixture& f = Get();
  std::vector<float> raw;
  double ta = 0, tb = 0, tc = 0;
  size_t i = 0;
  using Clock = std::chrono::steady_clock;
  for (auto _ : state) {
    auto t = Clock::now();
    Bare(f, i, &raw);
    ta += std::chrono::duration<double>(Clock::now() - t).count();
    t = Clock::now();
    benchmark::DoNotOptimize(Pipeline(f, i, &raw));
    tb += std::chrono::duration<double>(Clock::now() - t).count();
    t = Clock::now();
    PipelineAndWrite(f, i, &raw);
    tc += std::chrono::duration<double>(Clock::now() - t).count();
    ++i;
  }
  const double n = static_cast<double>(state.iterations());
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
BENCHMARK(BM_DepthPipeline)
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0)
    ->UseRealTime();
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
