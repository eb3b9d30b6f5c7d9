#include "inputs.hpp"

#include "cli_common.hpp"
#include "galvaplan/model/scenario_reader.hpp"

namespace galvaplan::cli {

model::Scenario LoadScenario(const std::string& path) {
  try {
    return model::ReadScenarioFile(path);
  } catch (const model::ScenarioError& e) {
    throw UsageError(e.what());
  }
}

model::FieldSchedule LoadSchedule(const std::string& path) {
  try {
    return model::FieldSchedule::ReadCsv(path);
  } catch (const model::ScheduleError& e) {
    throw UsageError(e.what());
  }
}

}  // namespace galvaplan::cli
