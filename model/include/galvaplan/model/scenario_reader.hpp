// Reading scenario files (YAML, docs/architecture.md, file formats). Every error names the file,
// the line and the key and says what was expected: syntax errors, unknown keys (with the nearest
// known key), wrong types, missing required keys, non-finite or absurd numbers, and everything
// Scenario::Validate() rejects.
#pragma once

#include <string>

#include "galvaplan/model/scenario.hpp"

namespace galvaplan::model {

/// Parses YAML text; `source` names it in messages. Throws ScenarioError.
Scenario ParseScenario(const std::string& yaml, const std::string& source);

/// Reads and parses a scenario file. Throws ScenarioError (also when it cannot be read).
Scenario ReadScenarioFile(const std::string& path);

}  // namespace galvaplan::model
