// Reads a scenario, plans it with galvaplan's default method and prints the duration: the
// smallest program a C++ project writes against the installed package.
#include <cstdio>
#include <exception>

#include "galvaplan/model/scenario_reader.hpp"
#include "galvaplan/planners/pipeline.hpp"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: consumer SCENARIO.yaml\n");
    return 2;
  }
  try {
    const galvaplan::model::Scenario scenario = galvaplan::model::ReadScenarioFile(argv[1]);
    const galvaplan::planners::PlanResult r = galvaplan::planners::Plan(scenario);
    std::printf("%s\n", r.summary.BriefReport().c_str());
    return r.summary.IsSuccess() ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "consumer: %s\n", e.what());
    return 2;
  }
}
