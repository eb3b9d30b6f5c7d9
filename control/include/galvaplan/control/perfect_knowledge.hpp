// PerfectKnowledge: what the best possible controller could do for one cell of a closed-loop run.
//
// A controller sees its cell through a noisy, late camera, and knows neither the cell's own
// parameters nor where on its spiral it is. An oracle knows all of it: cell i's β, f0n, L and R
// (Table 1's, mismatched by the plant), the pose it really starts from, and the phase θ of its
// spiral sway (Sec. 3.5: the body axis b = φ + φ̄(t), φ̄(t) = arctan(−ω V_Ȳ/V_X̄ sin(ω t / V_X̄ +
// θ))). For the oracle the closed loop is an open-loop optimal control problem: collocation
// (optimal_control/collocation.hpp) on the scenario with the cell's parameters, its start and its
// sway as the planned sway (the brown noise, σ = 8e-9 /√s, dropped: over 20 s it moves the axis
// by less than 1e-7 of itself), then the schedule played open loop in the very plant cell i is
// (model::Plant: the full 6-state model, Eq. 10, with the electrodes' limits). After the plan's
// end the oracle swims on along its mean axis (the field along the body axis: no torque), as a
// controller would, while the plant's judge finishes: a heading window is judged on the
// direction of travel over the sway period around the arrival, half of it after the plan.
//
// What the outcome means.
//  - Planned and the plant succeeds: cell i can be taken through; the plan's duration is the
//    shortest any controller could take it in (up to the solver's local optimum).
//  - No plan: collocation found none from its default guess (Ipopt's local infeasibility or its
//    iteration limit). In an open chamber that is mostly the solver's limit (the re-planner takes
//    cells through that the oracle found no plan for). Near a wall it can be the cell's doom: a
//    cell whose swaying axis starts pointed at a wall 150 µm away, at a phase where
//    the sway turns it further out, swims into the wall before the strongest torque (5.3 rad/s
//    at 5 V/cm, Eq. 5) turns it round. docs/control.md gives the share of such cells per example
//    (bench/perfect_knowledge_bench.cpp), and, in the 300 µm channel, a sampling search over
//    field schedules that finds no way to keep those cells off the walls.
//  - With a response lag (PlantOptions::response_lag > 0) the plan is made through it
//    (model::Scenario::planned_response_lag): the cell acts on the field as the lag lets it.
#pragma once

#include <string>

#include "galvaplan/model/field_schedule.hpp"
#include "galvaplan/model/plant.hpp"
#include "galvaplan/model/scenario.hpp"
#include "galvaplan/optimal_control/collocation.hpp"

namespace galvaplan::control {

/// The scenario as an oracle sees cell `cell`: its own parameters and start, and its spiral
/// sway (when it sways) as the planned sway with the cell's phase at t = 0 and no noise.
model::Scenario PerfectKnowledgeScenario(const model::Scenario& scenario,
                                         const model::PlantCell& cell);

struct PerfectKnowledgeResult {
  /// The collocation solve on PerfectKnowledgeScenario (kSuccess: converged and verified).
  optimal_control::CollocationSolver::Summary::Termination planning =
      optimal_control::CollocationSolver::Summary::Termination::kInvalidProblem;
  /// The plan played open loop in the plant: kSucceeded when every waypoint was reached in
  /// order with nothing touched; kRunning when there was no plan to play.
  model::Plant::Status plant = model::Plant::Status::kRunning;
  double duration = 0.0;    ///< the plan's length [s] (0 without a plan)
  double completion = 0.0;  ///< when the plant's judge saw the route done [s] (0 unless done)
  std::string message;      ///< the solver's message, or why nothing was planned

  [[nodiscard]] bool succeeded() const { return plant == model::Plant::Status::kSucceeded; }
};

/// Plans for `cell` with perfect knowledge and plays the plan in the plant (see above). Throws
/// model::ScenarioError when `scenario` is invalid; everything else (a response lag, no plan)
/// is reported in the result.
PerfectKnowledgeResult PlanWithPerfectKnowledge(
    const model::Scenario& scenario, const model::PlantCell& cell,
    const optimal_control::CollocationSolver::Options& options = {});

}  // namespace galvaplan::control
