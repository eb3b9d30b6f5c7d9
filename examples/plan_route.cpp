// Plan a waypoint route with the library and print the field schedule.
//
//   build/examples/plan_route [SCENARIO.yaml] [ompl|collocation|ompl+collocation] [SEED]
//
// Reads the scenario (default: the 5-waypoint zigzag), runs the pipeline — the same call as
// `galvaplan plan` — and prints the brief report and the schedule's rows in V/cm. Uses only
// the public API: galvaplan/model and galvaplan/planners.
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "galvaplan/model/scenario_reader.hpp"
#include "galvaplan/model/units.hpp"
#include "galvaplan/planners/pipeline.hpp"

#ifndef GALVAPLAN_SOURCE_DIR
#define GALVAPLAN_SOURCE_DIR "."
#endif

int main(int argc, char** argv) {
  using namespace galvaplan;
  const std::string path =
      argc > 1 ? argv[1] : GALVAPLAN_SOURCE_DIR "/examples/scenarios/zigzag5.yaml";
  planners::PlanOptions options;
  options.method = planners::Method::kOmpl;
  if (argc > 2 && !planners::ParseMethod(argv[2], &options.method)) {
    std::fprintf(stderr, "unknown method '%s' (collocation, ompl, ompl+collocation)\n", argv[2]);
    return 2;
  }
  if (argc > 3) options.kinodynamic.seed = std::strtoull(argv[3], nullptr, 10);
  try {
    const model::Scenario scenario = model::ReadScenarioFile(path);
    const planners::PlanResult result = planners::Plan(scenario, options);
    std::printf("%s\n", result.summary.BriefReport().c_str());
    if (!result.summary.IsSuccess()) {
      std::printf("%s\n", result.summary.FullReport().c_str());
      return 1;
    }
    std::printf("%10s %12s %12s\n", "t_s", "Ex_V_per_cm", "Ey_V_per_cm");
    for (const auto& row : result.schedule.rows()) {
      std::printf("%10.4f %12.4f %12.4f\n", row.time,
                  model::units::ToVoltsPerCentimetre(row.field.x()),
                  model::units::ToVoltsPerCentimetre(row.field.y()));
    }
    for (const auto& w : result.verification.waypoints) {
      std::printf("waypoint %zu reached at %.3f s\n", w.index, w.time);
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "plan_route: %s\n", e.what());
    return 2;
  }
}
