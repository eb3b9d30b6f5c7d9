// The oracle's plan for one cell; what it means is at the top of perfect_knowledge.hpp.
#include "galvaplan/control/perfect_knowledge.hpp"

#include <algorithm>
#include <cmath>

namespace galvaplan::control {

namespace {
// After the plan's end, how long the plant runs on for its judge (as RunClosedLoop gives a
// controller that has declared its work done) [s].
constexpr double kFinishGrace = 0.5;
constexpr double kLongestRun = 9.9e4;  // within the plant's 1e5 s [s]
}  // namespace

model::Scenario PerfectKnowledgeScenario(const model::Scenario& scenario,
                                         const model::PlantCell& cell) {
  model::Scenario s = scenario;
  s.cell = cell.cell;
  s.start = cell.start;
  s.planned_sway.reset();
  if (cell.sway) {
    s.planned_sway = cell.sway_parameters;
    s.planned_sway->noise_magnitude = 0.0;
  }
  s.planned_response_lag = scenario.plant.response_lag;  // the cell acts through the rig's lag
  return s;
}

PerfectKnowledgeResult PlanWithPerfectKnowledge(
    const model::Scenario& scenario, const model::PlantCell& cell,
    const optimal_control::CollocationSolver::Options& options) {
  scenario.Validate();
  PerfectKnowledgeResult result;
  const model::Scenario oracle = PerfectKnowledgeScenario(scenario, cell);
  const auto solved = optimal_control::CollocationSolver(options).Solve(oracle);
  result.planning = solved.summary.termination;
  result.message = solved.summary.message;
  if (!solved.summary.IsSuccess()) return result;
  result.duration = solved.schedule.Duration();

  // Played open loop in the plant, until its judge decides or the plan has ended long enough
  // for the judge (delayed T/2 with heading windows) to have seen it all. After the plan's end
  // the oracle swims on along the mean axis: the field along the body axis, no torque (a held
  // last field would turn the cell, and the plant judges a heading window on the direction of
  // travel over the sway period around the arrival, half of it after the plan's end).
  const double period = cell.sway ? cell.sway_parameters.Period() : 0.0;
  const double half_period = std::isfinite(period) ? 0.5 * period : 0.0;  // the judge's delay
  // (the plant sizes its paths by the time it may run, ≤ 1e5 s)
  const double run_for = std::min(result.duration + kFinishGrace + half_period, kLongestRun);
  model::Plant plant(scenario, run_for + 1.0);
  plant.Reset(cell, scenario.start_field);
  const double on =
      std::max(solved.schedule.FieldAt(result.duration).norm(), scenario.field.min_magnitude);
  while (plant.status() == model::Plant::Status::kRunning && plant.time() < run_for) {
    const double b = plant.body_angle();
    plant.Step(plant.time() <= result.duration
                   ? solved.schedule.FieldAt(plant.time())
                   : model::FieldVector(on * std::cos(b), on * std::sin(b)));
  }
  result.plant = plant.status();
  if (result.succeeded()) result.completion = plant.decided_time();
  return result;
}

}  // namespace galvaplan::control
