#pragma once

// climbsim.Scenario: a loaded scenario and where it came from, so that it
// can be loaded again with another seed (a generated truss depends on it).

#include <pybind11/pybind11.h>

#include <cstdint>
#include <optional>
#include <string>

#include "scenarios/scenario.h"

namespace climb::python {

struct ScenarioHandle {
  scenarios::Scenario value;
  std::string path;  // the file it was read from, or
  std::string text;  // the JSON text of the dict it was parsed from

  /// From a path or shipped name (scenarios::ResolveScenario) or a dict.
  static ScenarioHandle Load(const pybind11::handle& scenario,
                             std::optional<std::uint64_t> seed);
  /// Parsed from its path or text, with `seed` replacing the file's.
  scenarios::Scenario Parse(std::optional<std::uint64_t> seed) const;
  /// The same scenario with `seed` (none: as it is).
  scenarios::Scenario Reseeded(std::optional<std::uint64_t> seed) const;
};

}  // namespace climb::python
