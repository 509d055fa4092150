#include "common.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <filesystem>

#include "models/files.h"
#include "models/truss.h"
#include "scenarios/process.h"
#include "scenarios/run_record.h"
#include "sensors/dataset.h"
#include "sensors/renderer.h"
#include "sim/world.h"
#include "tem/point_cloud.h"

namespace climb::cli {

namespace fs = std::filesystem;

namespace {

// set by the handler, read on any thread (Scan's progress runs on its worker)
std::atomic<int> g_signal{0};
static_assert(std::atomic<int>::is_always_lock_free,
              "the signal handler needs a lock-free atomic");
extern "C" void OnSignal(int sig) { g_signal = sig; }

double Now() {
  return std::chrono::duration<double>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

}  // namespace

bool IsBadInput(const std::exception& e) {
  return dynamic_cast<const scenarios::ScenarioError*>(&e) ||
         dynamic_cast<const scenarios::UsageError*>(&e) ||
         dynamic_cast<const scenarios::RunRecordError*>(&e) ||
         dynamic_cast<const models::TrussError*>(&e) ||
         dynamic_cast<const models::FileError*>(&e) ||
         dynamic_cast<const std::invalid_argument*>(&e) ||
         dynamic_cast<const sensors::RenderError*>(&e) ||
         dynamic_cast<const sensors::DatasetError*>(&e) ||
         dynamic_cast<const sim::MujocoError*>(&e) ||
         dynamic_cast<const tem::CloudError*>(&e);
}

scenarios::Scenario Load(const std::string& arg,
                         std::optional<std::uint64_t> seed) {
  return scenarios::LoadScenario(scenarios::ResolveScenario(arg), seed);
}

tem::PointCloud ReadCloudAndWarn(const std::string& path,
                                 tem::CloudReadInfo* info) {
  tem::PointCloud cloud = tem::ReadCloud(path, info);
  for (const std::string& w : info->warnings) spdlog::warn("{}", w);
  return cloud;
}

CLI::Validator IntegerIn(long long lo, long long hi, const std::string& what) {
  return CLI::Validator(
      [=](std::string& text) -> std::string {
        try {
          size_t used = 0;
          const long long v = std::stoll(text, &used);
          if (used == text.size() && v >= lo && v <= hi) return "";
        } catch (const std::exception&) {
        }
        return fmt::format("'{}' is not allowed; expected {}", text, what);
      },
      what);
}

void CatchInterrupts() {
  for (int sig : {SIGINT, SIGTERM}) std::signal(sig, OnSignal);
}

void CheckInterrupted() {
  if (g_signal != 0) throw Interrupted{g_signal};
}

Progress::Progress(std::string label)
    : label_(std::move(label)), tty_(isatty(2)), start_(Now()) {}

void Progress::Update(int done, int total) {
  CheckInterrupted();
  const double seconds = Now() - start_;
  const double fps = seconds > 0 ? done / seconds : 0.0;
  if (tty_) {
    fmt::print(stderr, "\r{} {}/{} frames ({:.1f} frames/s)", label_, done,
               total, fps);
    if (done == total) fmt::print(stderr, "\n");
  } else if (done == total || done * 10 / total != (done - 1) * 10 / total) {
    fmt::print(stderr, "{} {}/{} frames ({:.1f} frames/s)\n", label_, done,
               total, fps);
  }
}

}  // namespace climb::cli
