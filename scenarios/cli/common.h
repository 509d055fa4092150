#pragma once

// What the climbsim subcommands share: exit codes, bad-input errors,
// scenario arguments, option validators, progress lines and the interrupt
// flag set by SIGINT/SIGTERM.

#include <CLI/CLI.hpp>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>

#include "scenarios/scenario.h"
#include "sensors/sensor_config.h"

namespace climb::tem {
struct PointCloud;
struct CloudReadInfo;
}  // namespace climb::tem

namespace climb::cli {

inline constexpr int kExitBadInput = 2;
inline constexpr const char* kDefaultScenario = "exp1";

using scenarios::UsageError;

/// Errors a user causes with their input (files, options, scenes).
bool IsBadInput(const std::exception& e);

// shared with the library (scenarios/scenario.h)
using scenarios::LimitFrames;
using scenarios::ResolveScenario;

/// A scenario argument (ResolveScenario) loaded; `seed` replaces the scenario's
/// seed (see scenarios::LoadScenario).
scenarios::Scenario Load(const std::string& arg,
                         std::optional<std::uint64_t> seed = std::nullopt);

/// Reads a PCD/PLY cloud (tem::ReadCloud) and prints the reader's warnings
/// (e.g. most points not finite) through spdlog, so that every subcommand
/// that reads a cloud says the same. Throws tem::CloudError.
tem::PointCloud ReadCloudAndWarn(const std::string& path,
                                 tem::CloudReadInfo* info);

/// A CLI11 validator for an integer option in [lo, hi], with a plain
/// message ("'x' is not allowed; expected <what>").
CLI::Validator IntegerIn(long long lo, long long hi, const std::string& what);

/// Thrown by CheckInterrupted after SIGINT or SIGTERM; main() reports it
/// and exits with 128 + signal (unwinding removes staging folders).
struct Interrupted {
  int signal;
};
/// Installs the SIGINT/SIGTERM handlers that CheckInterrupted reads.
void CatchInterrupts();
/// Throws Interrupted when a signal arrived (any thread may call it).
void CheckInterrupted();

/// A progress line on stderr that rewrites itself on a terminal and prints
/// plain lines (every 10%) otherwise; also checks for an interrupt.
class Progress {
 public:
  explicit Progress(std::string label);
  void Update(int done, int total);

 private:
  std::string label_;
  bool tty_;
  double start_;
};

}  // namespace climb::cli
