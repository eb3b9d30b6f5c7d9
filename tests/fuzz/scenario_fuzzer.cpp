// libFuzzer target: the scenario reader must turn any input into a Scenario or a ScenarioError
// (never a crash, a hang or another exception). Build and run: make fuzz.
#include <cstddef>
#include <cstdint>
#include <string>

#include "galvaplan/model/scenario_reader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const galvaplan::model::Scenario s = galvaplan::model::ParseScenario(text, "fuzz.yaml");
    s.Validate();  // a returned scenario is always valid
  } catch (const galvaplan::model::ScenarioError&) {
  }
  return 0;
}
