#include "cli_common.h"

#include <fmt/format.h>
#include <mujoco/mujoco.h>

#include <filesystem>
#include <fstream>

#include "models/truss.h"
#include "sensors/dataset.h"
#include "sensors/renderer.h"
#include "sim/world.h"
#include "tem/point_cloud.h"

#ifndef CLIMBSIM_VERSION
#define CLIMBSIM_VERSION "dev"
#endif
#ifndef CLIMB_SCENARIO_DIR
#define CLIMB_SCENARIO_DIR "scenarios"
#endif

namespace climb::cli {

namespace fs = std::filesystem;

bool IsBadInput(const std::exception& e) {
  return dynamic_cast<const scenarios::ScenarioError*>(&e) ||
         dynamic_cast<const models::TrussError*>(&e) ||
         dynamic_cast<const UsageError*>(&e) ||
         dynamic_cast<const std::invalid_argument*>(&e) ||
         dynamic_cast<const sensors::RenderError*>(&e) ||
         dynamic_cast<const sensors::DatasetError*>(&e) ||
         dynamic_cast<const sim::MujocoError*>(&e) ||
         dynamic_cast<const tem::CloudError*>(&e);
}

std::string ResolveScenario(const std::string& arg) {
  if (fs::exists(arg)) return arg;
  const fs::path shipped = fs::path(CLIMB_SCENARIO_DIR) / (arg + ".yaml");
  if (arg.find('/') == std::string::npos && fs::exists(shipped))
    return shipped.string();
  throw UsageError(fmt::format(
      "scenario '{}' not found: give a path to a .yaml file or the name of a "
      "shipped scenario in {}",
      arg, CLIMB_SCENARIO_DIR));
}

scenarios::Scenario Load(const std::string& arg,
                         std::optional<std::uint64_t> seed) {
  const std::string path = ResolveScenario(arg);
  return scenarios::LoadScenario(path, seed);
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

nlohmann::json Versions() {
  return {{"climbsim", CLIMBSIM_VERSION},
          {"mujoco", fmt::format("{}.{}.{}", mj_version() / 100,
                                 mj_version() / 10 % 10, mj_version() % 10)}};
}

void WriteText(const fs::path& dir, const std::string& name,
               const std::string& text) {
  const fs::path tmp = dir / (name + ".tmp");
  {
    std::ofstream out(tmp, std::ios::binary);
    out << text;
    if (!out) {
      throw UsageError(fmt::format(
          "cannot write {}: check that the folder is writable (or choose "
          "another --out)",
          tmp.string()));
    }
  }
  fs::rename(tmp, dir / name);
}

std::string ShellQuote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

}  // namespace climb::cli
