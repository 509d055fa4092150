// libFuzzer target: the scenario loader. Any text goes to
// scenarios::ParseScenario (what LoadScenario does with a file's content)
// and to ParseModellingConfig (the loader of `model --config` files, the
// same reader). A ScenarioError is a correct rejection; any other exception,
// a crash, a hang or a sanitizer report is a finding.

#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_files.h"
#include "scenarios/scenario.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data,
                                      std::size_t size) {
  const std::string text(climb::fuzz::AsText(data, size));
  try {
    climb::scenarios::ParseScenario(text, "fuzz.yaml");
  } catch (const climb::scenarios::ScenarioError&) {
  }
  try {
    climb::scenarios::ParseModellingConfig(text, "fuzz.yaml");
  } catch (const climb::scenarios::ScenarioError&) {
  }
  return 0;
}
