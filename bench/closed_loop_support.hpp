// What the closed-loop benchmarks share: the example scenarios and a quantile of a sample.
#pragma once

#include <algorithm>
#include <cstddef>
#include <string>
#include <vector>

#include "galvaplan/model/scenario.hpp"
#include "galvaplan/model/scenario_reader.hpp"

namespace galvaplan::bench {

/// examples/scenarios/<name>.yaml (GALVAPLAN_SOURCE_DIR is the benchmark's compile definition).
inline model::Scenario Example(const std::string& name) {
  return model::ReadScenarioFile(std::string(GALVAPLAN_SOURCE_DIR) + "/examples/scenarios/" + name +
                                 ".yaml");
}

/// The q-quantile of v (the nearest rank below), 0 for none.
inline double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))];
}

}  // namespace galvaplan::bench
