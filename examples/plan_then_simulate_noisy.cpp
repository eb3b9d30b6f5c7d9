// Plan a route, then see how real cells would follow it: the planned schedule is applied to
// cells that sway and jitter as in Sec. 3.5 (spiral swimming plus brown noise) and whose
// shapes vary, and the fraction that still pass every waypoint in order is reported.
//
//   build/examples/plan_then_simulate_noisy [SCENARIO.yaml] [CELLS] [NOISE_PER_SQRT_S]
//
// Uses only the public API: the pipeline (galvaplan/planners/pipeline.hpp) and the model's
// verification with its Monte-Carlo option (galvaplan/model/verification.hpp).
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "galvaplan/model/scenario_reader.hpp"
#include "galvaplan/model/verification.hpp"
#include "galvaplan/planners/pipeline.hpp"

#ifndef GALVAPLAN_SOURCE_DIR
#define GALVAPLAN_SOURCE_DIR "."
#endif

int main(int argc, char** argv) {
  using namespace galvaplan;
  const std::string path =
      argc > 1 ? argv[1] : GALVAPLAN_SOURCE_DIR "/examples/scenarios/zigzag5.yaml";
  const int cells = argc > 2 ? std::atoi(argv[2]) : 200;
  const double noise = argc > 3 ? std::atof(argv[3]) : 8e-9;
  if (cells < 1 || !(noise >= 0.0)) {
    std::fprintf(stderr, "usage: %s [SCENARIO.yaml] [CELLS >= 1] [NOISE >= 0]\n", argv[0]);
    return 2;
  }
  try {
    const model::Scenario scenario = model::ReadScenarioFile(path);
    const planners::PlanResult plan = planners::Plan(scenario);  // the default method
    std::printf("%s\n", plan.summary.BriefReport().c_str());
    if (!plan.summary.IsSuccess()) return 1;

    for (const bool spiral : {false, true}) {
      model::VerificationOptions noisy;
      noisy.monte_carlo_cells = cells;
      noisy.seed = 2026;
      noisy.sway.noise_magnitude = noise;
      noisy.sway.spiral = spiral;
      const model::VerificationReport report =
          model::VerifySchedule(scenario, plan.schedule, noisy);
      if (!spiral) {
        std::printf("the planned cell (no sway): %s\n", report.passed ? "passes" : "fails");
      }
      std::printf("%d cells, noise %.3g /sqrt(s), %s: %.1f %% pass every waypoint in order\n",
                  report.monte_carlo_cells, noise,
                  spiral ? "with the spiral sway (Sec. 3.5)" : "without the spiral",
                  100.0 * report.monte_carlo_success.value_or(0.0));
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "plan_then_simulate_noisy: %s\n", e.what());
    return 2;
  }
}
