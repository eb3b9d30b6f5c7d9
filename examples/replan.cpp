// Re-planning from the state a cell is in: a plan, a cell that drifts off it, and re-plans that
// pick up from where the cell is with the field that is on — joined within the rate limit.
//
//   build/examples/replan [SCENARIO.yaml]
//
// The "cell" is the full model with a 5 % slower ciliary force than the one planned for, so it
// falls behind the plan. Every 0.5 s the rest of the route is re-planned from its measured pose
// with the field being applied fixed at the join (optimal_control/replanning.hpp): the problem
// is built once, seeded with the first plan, and each re-plan is warm-started from the last.
// Uses only the public API.
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "galvaplan/model/integrators.hpp"
#include "galvaplan/model/route_judge.hpp"
#include "galvaplan/model/scenario_reader.hpp"
#include "galvaplan/model/units.hpp"
#include "galvaplan/optimal_control/replanning.hpp"
#include "galvaplan/planners/pipeline.hpp"

#ifndef GALVAPLAN_SOURCE_DIR
#define GALVAPLAN_SOURCE_DIR "."
#endif

int main(int argc, char** argv) {
  using namespace galvaplan;
  const std::string path =
      argc > 1 ? argv[1] : GALVAPLAN_SOURCE_DIR "/examples/scenarios/zigzag5.yaml";
  try {
    const model::Scenario scenario = model::ReadScenarioFile(path);
    const planners::PlanResult first = planners::Plan(scenario);
    if (!first.summary.IsSuccess()) {
      std::printf("no plan: %s\n", first.summary.message.c_str());
      return 1;
    }
    std::printf("plan: %s\n", first.summary.BriefReport().c_str());

    // The cell in the dish: a little weaker than the model planned for.
    model::CellParameters real = scenario.cell;
    real.f0n *= 0.95;
    const model::ExponentialIntegrator cell{model::FullDynamics(real)};

    optimal_control::ReplanningProblem problem(scenario);
    problem.Seed(0.0, first.schedule);
    model::FieldSchedule plan = first.schedule;  // the schedule being applied, from plan_start
    double plan_start = 0.0;
    model::FullDynamics::State q =
        model::FullDynamics::AtRest(scenario.start.x, scenario.start.y, scenario.start.heading);
    model::WaypointSequence reached(scenario.waypoints);
    constexpr double kPeriod = 0.5;
    for (double t = 0.0; t < 60.0 && !reached.Complete(); t += kPeriod) {
      // Apply the current plan for one period; watch the waypoints go by.
      std::vector<model::FieldSchedule::Row> rows;
      for (double s = 0.0; s <= kPeriod + 1e-9; s += 0.01)
        rows.push_back({s, plan.FieldAt(t + s - plan_start)});
      model::SimulationOptions so;
      so.duration = kPeriod;
      so.output_interval = 1e-3;
      const auto run = cell.Simulate(q, model::FieldSchedule(rows), so);
      for (std::size_t i = 0; i < run.times.size(); ++i)
        reached.Add(t + run.times[i], model::PoseOf(run.states[i]));
      q = run.final_state;
      if (reached.Complete()) break;

      // Re-plan the rest from here, with the field being applied fixed at the join.
      optimal_control::StartState start;
      start.pose = model::PoseOf(q);
      start.field = plan.FieldAt(t + kPeriod - plan_start);
      start.time = t + kPeriod;
      const std::vector<model::Waypoint> rest(scenario.waypoints.begin() + reached.next(),
                                              scenario.waypoints.end());
      const auto replan = problem.Solve(start, rest);
      std::printf("t = %4.1f s, %zu waypoint(s) ahead: %s\n", start.time, rest.size(),
                  replan.summary.BriefReport().c_str());
      if (replan.summary.IsSuccess()) {
        const model::FieldVector jump = replan.schedule.rows().front().field - *start.field;
        std::printf("  joins at (%.3f, %.3f) V/cm, |jump| = %.2g V/cm; %.3f s to go\n",
                    model::units::ToVoltsPerCentimetre(start.field->x()),
                    model::units::ToVoltsPerCentimetre(start.field->y()),
                    model::units::ToVoltsPerCentimetre(jump.norm()), replan.schedule.Duration());
        plan = replan.schedule;
        plan_start = start.time;
      }
    }
    std::printf("%s: %zu/%zu waypoints reached\n", reached.Complete() ? "done" : "stopped",
                reached.next(), scenario.waypoints.size());
    return reached.Complete() ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  }
}
