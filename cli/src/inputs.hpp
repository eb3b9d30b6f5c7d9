// Reading the inputs shared by several subcommands; any problem is a UsageError naming the
// file and line (exit status 2).
#pragma once

#include <string>

#include "galvaplan/model/field_schedule.hpp"
#include "galvaplan/model/scenario.hpp"

namespace galvaplan::cli {

model::Scenario LoadScenario(const std::string& path);
model::FieldSchedule LoadSchedule(const std::string& path);

}  // namespace galvaplan::cli
