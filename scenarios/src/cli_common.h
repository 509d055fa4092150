#pragma once

// Helpers shared by the climbsim subcommands (climbsim_main.cc and the
// subcommands in their own files, e.g. plan_command.cc).

#include <CLI/CLI.hpp>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>

#include "scenarios/scenario.h"

namespace climb::cli {

inline constexpr int kExitBadInput = 2;
inline constexpr const char* kDefaultScenario = "exp1";

/// Bad input from the user: reported as "error: ..." with exit code 2.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Errors a user causes with their input (files, options, scenes).
bool IsBadInput(const std::exception& e);

/// A scenario argument is a path, or the name of a shipped scenario
/// ("exp1"). Throws UsageError when neither exists.
std::string ResolveScenario(const std::string& arg);
/// `seed` replaces the scenario's seed (see scenarios::LoadScenario).
scenarios::Scenario Load(const std::string& arg,
                         std::optional<std::uint64_t> seed = std::nullopt);

/// A CLI11 validator for an integer option in [lo, hi], with a plain
/// message ("'x' is not allowed; expected <what>").
CLI::Validator IntegerIn(long long lo, long long hi, const std::string& what);

/// Writes `text` to dir/name through a temporary name (dir/name.tmp, then
/// rename). Throws UsageError naming the file when it cannot be written.
void WriteText(const std::filesystem::path& dir, const std::string& name,
               const std::string& text);

/// `s` single-quoted for /bin/sh.
std::string ShellQuote(const std::string& s);

/// {"climbsim": version, "mujoco": version}
nlohmann::json Versions();

}  // namespace climb::cli
