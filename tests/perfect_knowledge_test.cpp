// The oracle's plan: the scenario it sees, and what it can and cannot save.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include "galvaplan/control/perfect_knowledge.hpp"
#include "galvaplan/model/analysis.hpp"
#include "galvaplan/model/scenario_reader.hpp"

namespace galvaplan::control {
namespace {

constexpr double kPi = std::numbers::pi;

// A 300 µm channel with one waypoint on its axis; the start is given.
model::Scenario Channel(double y_um, double heading_deg, const std::string& plant) {
  return model::ParseScenario("start: {x_um: 0, y_um: " + std::to_string(y_um) +
                                  ", heading_deg: " + std::to_string(heading_deg) + R"(}
field: {max_V_per_cm: 5.0, min_V_per_cm: 0.5}
chamber: {x_min_um: -200, x_max_um: 2500, y_min_um: -150, y_max_um: 150}
waypoints: [{x_um: 1000, y_um: 0, radius_um: 50}]
max_duration_s: 10
)" + plant,
                              "channel");
}

const char* kQuiet =
    "plant: {sway: none, noise_magnitude: 0, mismatch_fraction: 0, start_error_um: 0, "
    "start_error_deg: 0, position_noise_um: 0, angle_noise_deg: 0}\n";

TEST(PerfectKnowledge, ScenarioIsTheCellsOwnParametersStartAndSway) {
  const model::Scenario s = Channel(0, 0, "");  // the reference condition
  const model::PlantCell cell = model::DrawPlantCell(s, 1, 3);
  ASSERT_TRUE(cell.sway);
  const model::Scenario o = PerfectKnowledgeScenario(s, cell);
  EXPECT_EQ(o.cell.beta, cell.cell.beta);
  EXPECT_EQ(o.cell.f0n, cell.cell.f0n);
  EXPECT_EQ(o.cell.half_length, cell.cell.half_length);
  EXPECT_EQ(o.cell.half_width, cell.cell.half_width);
  EXPECT_NE(o.cell.beta, s.cell.beta);  // mismatched: the oracle's cell is not the scenario's
  EXPECT_EQ(o.start.x, cell.start.x);
  EXPECT_EQ(o.start.y, cell.start.y);
  EXPECT_EQ(o.start.heading, cell.start.heading);
  ASSERT_TRUE(o.planned_sway.has_value());
  EXPECT_EQ(o.planned_sway->phase, cell.sway_parameters.phase);
  EXPECT_EQ(o.planned_sway->angular_velocity, cell.sway_parameters.angular_velocity);
  EXPECT_EQ(o.planned_sway->noise_magnitude, 0.0);

  model::PlantCell still = cell;
  still.sway = false;
  EXPECT_FALSE(PerfectKnowledgeScenario(s, still).planned_sway.has_value());
}

// The nominal cell without perturbations: the oracle's problem is the scenario itself.
TEST(PerfectKnowledge, QuietNominalCellGetsTheNominalPlan) {
  const model::Scenario s = Channel(0, 0, kQuiet);
  const PerfectKnowledgeResult r = PlanWithPerfectKnowledge(s, model::DrawPlantCell(s, 1, 0));
  ASSERT_TRUE(r.succeeded()) << r.message;
  const auto nominal = optimal_control::CollocationSolver().Solve(s);
  ASSERT_TRUE(nominal.summary.IsSuccess());
  constexpr double kSameSolve = 1e-12;  // the same problem, solved the same way
  EXPECT_NEAR(r.duration, nominal.summary.duration, kSameSolve);
  // The plant reaches the waypoint within the plan (the plan reaches a disc shrunk by the
  // solver's waypoint margin), give or take a tick of the 1 kHz plant.
  constexpr double kTick = 1e-3;
  EXPECT_GT(r.completion, 0.0);
  EXPECT_LE(r.completion, r.duration + kTick);
}

// Independent derivation: a path whose curvature is at most 1/R_min, starting at heading θ0
// toward a wall, climbs at least R_min (1 − cos θ0) before it is level (the tightest turn climbs
// least; turning the other way climbs more), and a cell cannot stop (it swims at ≥ 0.4 mm/s at
// any field, Eq. 11). A cell 50 µm from the wall at 80° must touch it.
TEST(PerfectKnowledge, ACellAimedAtANearWallCannotBeSaved) {
  const model::Scenario doomed = Channel(100, 80, kQuiet);
  double r_min = INFINITY;
  for (int k = 1; k <= 10; ++k) {
    const double magnitude = doomed.field.min_magnitude +
                             (doomed.field.max_magnitude - doomed.field.min_magnitude) * k / 10.0;
    r_min = std::min(r_min, model::TightestLeftTurn(doomed.cell, magnitude).radius);
  }
  const double climb = r_min * (1.0 - std::cos(80.0 * kPi / 180.0));
  const double room = 50e-6;
  ASSERT_GT(climb, 2.0 * room) << "the derivation's premise: the tightest turn climbs far more";
  const PerfectKnowledgeResult r =
      PlanWithPerfectKnowledge(doomed, model::DrawPlantCell(doomed, 1, 0));
  EXPECT_FALSE(r.succeeded()) << r.message;
  EXPECT_NE(r.planning, optimal_control::CollocationSolver::Summary::Termination::kSuccess);

  // The same cell in the same place, heading along the channel, is taken through.
  const model::Scenario level = Channel(100, 0, kQuiet);
  EXPECT_TRUE(PlanWithPerfectKnowledge(level, model::DrawPlantCell(level, 1, 0)).succeeded());
}

// A heading window is judged half a sway period behind the cell; with a slow sway (ω = 0.05
// rad/s: T = 126 s) the oracle's run must still fit the plant it builds.
TEST(PerfectKnowledge, ASlowSwayWithAHeadingWindowRunsToTheJudgesEnd) {
  const model::Scenario s = model::ParseScenario(R"(start: {x_um: 0, y_um: 0, heading_deg: 0}
waypoints: [{x_um: 600, y_um: 0, radius_um: 50, heading_deg: 0, heading_tol_deg: 60}]
max_duration_s: 10
plant: {sway_omega_rad_per_s: 0.05, sway_amplitude: 0.01, noise_magnitude: 0,
        mismatch_fraction: 0, start_error_um: 0, start_error_deg: 0}
)",
                                                 "slow sway");
  const model::PlantCell cell = model::DrawPlantCell(s, 1, 0);
  ASSERT_TRUE(cell.sway);
  PerfectKnowledgeResult r;
  ASSERT_NO_THROW(r = PlanWithPerfectKnowledge(s, cell));
  EXPECT_TRUE(r.succeeded()) << r.message;
}

// Through the rig's response lag the oracle plans for the lag (the cell acts on the field as the
// lag lets it), and its plan, played in the lagged plant, takes the quiet cell through; the plan
// is longer than without the lag (the field is felt late).
TEST(PerfectKnowledge, PlansThroughAResponseLag) {
  model::Scenario s = Channel(0, 0, kQuiet);
  const PerfectKnowledgeResult prompt = PlanWithPerfectKnowledge(s, model::DrawPlantCell(s, 1, 0));
  ASSERT_TRUE(prompt.succeeded()) << prompt.message;
  s.plant.response_lag = 0.1;
  const model::PlantCell cell = model::DrawPlantCell(s, 1, 0);
  EXPECT_EQ(PerfectKnowledgeScenario(s, cell).planned_response_lag, 0.1);
  const PerfectKnowledgeResult lagged = PlanWithPerfectKnowledge(s, cell);
  ASSERT_TRUE(lagged.succeeded()) << lagged.message;
  EXPECT_GT(lagged.duration, prompt.duration);
}

}  // namespace
}  // namespace galvaplan::control
