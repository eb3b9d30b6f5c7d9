// The closed-loop plant: the cell's draws, the sway's mean axis, the camera, the lag, the
// electrodes and the judge.
#include "galvaplan/model/plant.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "allocation_counter.hpp"
#include "galvaplan/model/integrators.hpp"
#include "galvaplan/model/scenario_reader.hpp"

namespace galvaplan::model {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;

// A plant with every perturbation off but the ones a test switches on.
Scenario Quiet(const std::string& extra = "") {
  return ParseScenario(R"(start: {x_um: 0, y_um: 0, heading_deg: 60}
waypoints: [{x_um: 100000, y_um: 0, radius_um: 25}]
plant: {sway: none, noise_magnitude: 0, mismatch_fraction: 0, start_error_um: 0,
        start_error_deg: 0, position_noise_um: 0, angle_noise_deg: 0, camera_latency_ms: 0)" +
                           extra + R"(}
)",
                       "quiet");
}

TEST(PlantCell, DrawsStayWithinTheirRangesAndDependOnSeedAndIndexOnly) {
  const Scenario s = ParseScenario(R"(start: {x_um: 100, y_um: -50, heading_deg: 30}
waypoints: [{x_um: 1000, y_um: 0}]
plant: {mismatch_fraction: 0.2, start_error_um: 10, start_error_deg: 10, sway_omega_spread: 0.1,
        sway_amplitude_spread: 0.3}
)",
                                   "draws");
  const CellParameters base = s.cell;
  for (int i = 0; i < 500; ++i) {
    const PlantCell c = DrawPlantCell(s, 7, i);
    EXPECT_TRUE(c.cell.IsValid());
    for (double ratio :
         {c.cell.beta / base.beta, c.cell.f0n / base.f0n, c.cell.half_length / base.half_length,
          c.cell.half_width / base.half_width}) {
      EXPECT_GE(ratio, 0.8 - 1e-12);
      EXPECT_LE(ratio, 1.2 + 1e-12);
    }
    EXPECT_LE(std::hypot(c.start.x - 100e-6, c.start.y + 50e-6), 10e-6 * (1 + 1e-12));
    EXPECT_LE(std::abs(c.start.heading - 30 * kDeg), 10 * kDeg * (1 + 1e-12));
    EXPECT_GE(c.sway_parameters.phase, 0.0);
    EXPECT_LT(c.sway_parameters.phase, 2 * kPi);
    EXPECT_NEAR(c.sway_parameters.angular_velocity, 2.0, 0.2 + 1e-12);
    EXPECT_NEAR(c.sway_parameters.amplitude_y, 1.0, 0.3 + 1e-12);
  }
  const PlantCell a = DrawPlantCell(s, 7, 3), b = DrawPlantCell(s, 7, 3);
  EXPECT_EQ(a.cell.beta, b.cell.beta);
  EXPECT_EQ(a.sway_parameters.phase, b.sway_parameters.phase);
  EXPECT_NE(a.cell.beta, DrawPlantCell(s, 8, 3).cell.beta);
  EXPECT_NE(a.cell.beta, DrawPlantCell(s, 7, 4).cell.beta);
  // Switching one perturbation off leaves the others' draws as they were.
  Scenario no_mismatch = s;
  no_mismatch.plant.mismatch_fraction = 0.0;
  const PlantCell c = DrawPlantCell(no_mismatch, 7, 3);
  EXPECT_EQ(c.cell.beta, base.beta);
  EXPECT_EQ(c.sway_parameters.phase, a.sway_parameters.phase);
  EXPECT_EQ(c.start.x, a.start.x);
}

TEST(PlantCell, StartErrorIsUniformOverTheDisc) {
  // Uniform in a disc: P(r < R/√2) = 1/2. Over 4000 cells the fraction inside has standard
  // error 0.8 %; ±4 % is five of them.
  Scenario s = Quiet("");
  s.plant.start_error = 10e-6;
  int inside = 0;
  const int n = 4000;
  for (int i = 0; i < n; ++i) {
    const PlantCell c = DrawPlantCell(s, 11, i);
    inside += std::hypot(c.start.x, c.start.y) < 10e-6 / std::sqrt(2.0);
  }
  EXPECT_NEAR(static_cast<double>(inside) / n, 0.5, 0.04);
}

TEST(Plant, WithoutPerturbationsItIsTheFullModel) {
  // Sway, noise, mismatch, start error and lag off, a constant field: the plant's cell is the
  // schedule integrator's at the same step (the same ETDRK4), to rounding.
  const Scenario s = Quiet("");
  Plant plant(s, 5.0);
  const FieldVector e(300.0, 200.0);
  plant.Reset(DrawPlantCell(s, 1, 0), e);
  for (int k = 0; k < 2000; ++k)
    plant.Step(e);
  const ExponentialIntegrator sim(FullDynamics(s.cell), {1e-3});
  SimulationOptions so;
  so.duration = 2.0;
  const auto r =
      sim.Simulate(FullDynamics::AtRest(0, 0, 60 * kDeg), FieldSchedule::Constant(e), so);
  EXPECT_NEAR(plant.state()[0], r.final_state[0], 1e-12);  // 1e-6 µm
  EXPECT_NEAR(plant.state()[1], r.final_state[1], 1e-12);
  EXPECT_NEAR(plant.state()[4], r.final_state[4], 1e-9);
  EXPECT_EQ(plant.clipped_ticks(), 0);
}

TEST(Plant, TheSwaysMeanAxisFollowsTheDeterministicModel) {
  // Under a constant field the deterministic cell turns to the field's direction and swims at
  // F(0)/D. A swaying cell, whatever its phase, does the same on average: its displacement over
  // each whole sway period (π s) points along the field once the turn is over, and its mean
  // speed is within 5 % of the deterministic one (measured: 3 % slower, the cilia acting off
  // axis for most of the period).
  Scenario s = Quiet("");
  s.plant.sway = true;
  const double psi = 120 * kDeg;
  const FieldVector e = 500.0 * FieldVector(std::cos(psi), std::sin(psi));
  const double v = OverdampedDynamics(s.cell).Rates(psi, e).head<2>().norm();
  Plant plant(s, 13.0);
  const long period = std::lround(kPi / plant.period());
  for (int cell = 0; cell < 6; ++cell) {
    plant.Reset(DrawPlantCell(s, 3, cell), e);
    std::vector<Eigen::Vector2d> path;
    double sway = 0.0;  // the largest angle between the body axis and the field, late in the run
    for (int k = 0; k < 12000; ++k) {
      path.emplace_back(plant.state()[0], plant.state()[1]);
      if (k > 8000)
        sway = std::max(sway, std::abs(std::remainder(plant.body_angle() - psi, 2 * kPi)));
      plant.Step(e);
    }
    for (long k = 4000; k + period < 12000; k += period / 3) {
      const Eigen::Vector2d d =
          path[static_cast<std::size_t>(k + period)] - path[static_cast<std::size_t>(k)];
      EXPECT_NEAR(std::remainder(std::atan2(d.y(), d.x()) - psi, 2 * kPi), 0.0, 0.1 * kDeg)
          << "cell " << cell << " at " << k;
      EXPECT_NEAR(d.norm() / kPi / v, 1.0, 0.05);
    }
    // ... while the body axis sways about it by nearly the spiral's arctan(2) = 63°.
    EXPECT_GT(sway, 50 * kDeg);
    EXPECT_LT(sway, 64 * kDeg);
  }
}

TEST(Plant, TheCameraShowsThePastByItsLatency) {
  Scenario s = Quiet("");
  s.plant.camera_latency = 0.05;
  s.plant.camera_rate = 100.0;
  Plant plant(s, 5.0);
  plant.Reset(DrawPlantCell(s, 1, 0), FieldVector(500, 0));
  std::vector<Eigen::Vector3d> truth;  // x, y, body at every tick
  for (int k = 0; k < 1000; ++k) {
    truth.emplace_back(plant.state()[0], plant.state()[1], plant.body_angle());
    const CameraFrame* f = plant.latest_frame();
    const double t = plant.time();
    if (t < 0.05 - 1e-9) {
      EXPECT_EQ(f, nullptr) << t;
    } else {
      ASSERT_NE(f, nullptr) << t;
      // The newest frame delivered: taken at the last 10 ms mark at or before t − 50 ms.
      const double expected = std::floor((t - 0.05) / 0.01 + 1e-6) * 0.01;
      EXPECT_NEAR(f->time, expected, 1e-9) << t;
      const auto taken = static_cast<std::size_t>(std::lround(f->time / plant.period()));
      EXPECT_EQ(f->position.x(), truth[taken].x());
      EXPECT_EQ(f->position.y(), truth[taken].y());
      EXPECT_NEAR(f->body_angle, std::remainder(truth[taken].z(), 2 * kPi), 1e-15);
    }
    plant.Step(FieldVector(500, 0));
  }
}

TEST(Plant, CameraNoiseHasTheGivenSpread) {
  Scenario s = Quiet("");
  s.plant.position_noise = 2e-6;
  s.plant.angle_noise = 2 * kDeg;
  s.plant.camera_rate = 1000.0;
  Plant plant(s, 5.0);
  plant.Reset(DrawPlantCell(s, 1, 0), FieldVector(500, 0));
  // n = 4000 frames: the sample variance's relative standard error is √(2/n) = 2.2 %; ±10 %.
  double sx = 0, sa = 0;
  int n = 0;
  for (int k = 0; k < 4000; ++k) {
    const CameraFrame* f = plant.latest_frame();
    ASSERT_NE(f, nullptr);
    sx += std::pow(f->position.x() - plant.state()[0], 2);
    sa += std::pow(std::remainder(f->body_angle - plant.body_angle(), 2 * kPi), 2);
    ++n;
    plant.Step(FieldVector(500, 0));
  }
  EXPECT_NEAR(std::sqrt(sx / n) / 2e-6, 1.0, 0.1);
  EXPECT_NEAR(std::sqrt(sa / n) / (2 * kDeg), 1.0, 0.1);
}

TEST(Plant, TheFieldTheCellActsOnLagsTheAppliedOne) {
  // Free start, a 5 V/cm command held from t = 0, τ = 100 ms: E_c(t) = E (1 − e^{−t/τ}).
  Scenario s = Quiet("");
  s.plant.response_lag = 0.1;
  Plant plant(s, 5.0);
  plant.Reset(DrawPlantCell(s, 1, 0));
  const FieldVector e(300.0, -400.0);
  for (int k = 0; k < 500; ++k) {
    plant.Step(e);
    EXPECT_EQ(plant.applied_field(), e);
    const double expected = 1.0 - std::exp(-plant.time() / 0.1);
    EXPECT_NEAR((plant.acting_field() - expected * e).norm(), 0.0, 1e-9 * e.norm());
  }
  // Without the lag the cell acts on the applied field at once.
  s.plant.response_lag = 0.0;
  Plant prompt(s, 5.0);
  prompt.Reset(DrawPlantCell(s, 1, 0));
  prompt.Step(e);
  EXPECT_EQ(prompt.acting_field(), e);
}

TEST(Plant, TheElectrodesKeepTheRateAndTheMagnitudeAndCountWhatTheyClip) {
  Scenario s = Quiet("");  // 5 V/cm, 25 V/cm/s: at most 0.025 V/cm (2.5 V/m) per 1 ms tick
  Plant plant(s, 5.0);
  plant.Reset(DrawPlantCell(s, 1, 0), FieldVector(500, 0));
  FieldVector before = plant.applied_field();
  plant.Step(FieldVector(-500, 0));  // a reversal: clipped to a 2.5 V/m step
  EXPECT_NEAR((plant.applied_field() - before).norm(), 2.5, 1e-9);
  EXPECT_EQ(plant.clipped_ticks(), 1);
  plant.Reset(DrawPlantCell(s, 1, 0), FieldVector(500, 0));
  plant.Step(FieldVector(500, 2.0));  // within the rate, but beyond E_max: projected
  EXPECT_NEAR(plant.applied_field().norm(), 500.0, 1e-9);
  EXPECT_GT(plant.applied_field().y(), 1.9);
  EXPECT_EQ(plant.clipped_ticks(), 1);
  before = plant.applied_field();
  plant.Step(FieldVector(std::nan(""), 0));  // held
  EXPECT_EQ(plant.applied_field(), before);
  EXPECT_EQ(plant.clipped_ticks(), 2);
  plant.Step(before);  // within everything: not clipped
  EXPECT_EQ(plant.clipped_ticks(), 2);
  // A free start applies the first command whole; the rate holds from the second.
  plant.Reset(DrawPlantCell(s, 1, 0));
  plant.Step(FieldVector(0, 500));
  EXPECT_EQ(plant.applied_field(), FieldVector(0, 500));
  EXPECT_EQ(plant.clipped_ticks(), 0);
  plant.Step(FieldVector(500, 0));
  EXPECT_NEAR((plant.applied_field() - FieldVector(0, 500)).norm(), 2.5, 1e-9);
  // The field off is not a first command: switched on later, it is still applied whole.
  plant.Reset(DrawPlantCell(s, 1, 0));
  for (int k = 0; k < 10; ++k)
    plant.Step(FieldVector::Zero());
  EXPECT_EQ(plant.applied_field(), FieldVector::Zero());
  plant.Step(FieldVector(0, 500));
  EXPECT_EQ(plant.applied_field(), FieldVector(0, 500));
  EXPECT_EQ(plant.clipped_ticks(), 0);
  plant.Step(FieldVector(500, 0));
  EXPECT_NEAR((plant.applied_field() - FieldVector(0, 500)).norm(), 2.5, 1e-9);
}

TEST(Plant, TouchingAnObstacleFailsEvenWhenTheWaypointIsReached) {
  Scenario s = ParseScenario(R"(start: {x_um: 0, y_um: 0, heading_deg: 0}
obstacles: [{x_um: 500, y_um: 10, radius_um: 50}]
waypoints: [{x_um: 1000, y_um: 0, radius_um: 25}]
plant: {sway: none, noise_magnitude: 0, mismatch_fraction: 0, start_error_um: 0,
        start_error_deg: 0}
)",
                             "obstacle");
  Plant plant(s, 5.0);
  plant.Reset(DrawPlantCell(s, 1, 0), FieldVector(500, 0));
  while (plant.status() == Plant::Status::kRunning && plant.time() < 4.0)
    plant.Step(FieldVector(500, 0));
  EXPECT_EQ(plant.status(), Plant::Status::kCollision);
  // Enters where y = 0 meets the disc, x = 500 − √(50² − 10²) µm, at 800 µm/s (plus M/D).
  const double v = 2 * s.cell.RegularSpeed();
  EXPECT_NEAR(plant.decided_time(),
              (500e-6 - std::sqrt(2400.0) * 1e-6) / v + s.cell.TranslationalRelaxationTime(),
              1.5e-3);  // the tick on which it is seen
  // Without the obstacle the same cell succeeds, at the verification's time.
  s.obstacles.clear();
  Plant clear(s, 5.0);
  clear.Reset(DrawPlantCell(s, 1, 0), FieldVector(500, 0));
  while (clear.status() == Plant::Status::kRunning && clear.time() < 4.0)
    clear.Step(FieldVector(500, 0));
  EXPECT_EQ(clear.status(), Plant::Status::kSucceeded);
  EXPECT_NEAR(clear.decided_time(), 975e-6 / v + s.cell.TranslationalRelaxationTime(), 1e-6);
}

TEST(Plant, LeavingTheChamberFails) {
  const Scenario s = ParseScenario(R"(start: {x_um: 0, y_um: 0, heading_deg: 0}
chamber: {x_min_um: -100, x_max_um: 2000, y_min_um: -50, y_max_um: 50}
waypoints: [{x_um: 1000, y_um: 0, radius_um: 25}]
plant: {sway: none, mismatch_fraction: 0, start_error_um: 0, start_error_deg: 0}
)",
                                   "chamber");
  Plant plant(s, 5.0);
  plant.Reset(DrawPlantCell(s, 1, 0), FieldVector(0, 500));  // straight up out of the channel
  while (plant.status() == Plant::Status::kRunning && plant.time() < 4.0)
    plant.Step(FieldVector(0, 500));
  EXPECT_EQ(plant.status(), Plant::Status::kChamber);
}

TEST(Plant, HeadingWindowsAreJudgedOnTheDirectionOfTravel) {
  // A swaying cell swims along +X (its body swings by ±63° and its path by ±350 µm, its
  // direction of travel does not):
  // a waypoint asking for heading 0 ± 10° is reached, one asking for 40° ± 10° is not. The
  // judge runs half a sway period behind.
  Scenario s = Quiet("");
  s.plant.sway = true;
  s.start.heading = 0.0;
  s.waypoints = {Waypoint{Eigen::Vector2d(2000e-6, 0), 400e-6, 0.0, 10 * kDeg}};
  Plant plant(s, 10.0);
  EXPECT_NEAR(plant.judge_delay(), 0.0, 1e-12);  // before a Reset: no cell yet
  int reached = 0;
  for (int cell = 0; cell < 8; ++cell) {
    plant.Reset(DrawPlantCell(s, 5, cell), FieldVector(500, 0));
    EXPECT_NEAR(plant.judge_delay(), kPi / 2, 1e-3);
    while (plant.status() == Plant::Status::kRunning && plant.time() < 8.0)
      plant.Step(FieldVector(500, 0));
    reached += plant.status() == Plant::Status::kSucceeded;
  }
  EXPECT_EQ(reached, 8);
  s.waypoints[0].heading = 40 * kDeg;
  Plant wrong(s, 10.0);
  for (int cell = 0; cell < 8; ++cell) {
    wrong.Reset(DrawPlantCell(s, 5, cell), FieldVector(500, 0));
    while (wrong.status() == Plant::Status::kRunning && wrong.time() < 8.0)
      wrong.Step(FieldVector(500, 0));
    EXPECT_EQ(wrong.status(), Plant::Status::kRunning) << cell;
  }
}

TEST(Plant, AWallAfterTheRouteIsCompletedIsNotJudged) {
  // The swaying cell of the test above, in a chamber whose wall lies 600 µm past the disc: it
  // reaches the disc, and swims into the wall before the judge (T/2 behind) has seen it do so —
  // a success, as without the delay. A wall met before the disc still fails the run.
  Scenario s = Quiet("");
  s.plant.sway = true;
  s.start.heading = 0.0;
  s.waypoints = {Waypoint{Eigen::Vector2d(2000e-6, 0), 400e-6, 0.0, 10 * kDeg}};
  s.chamber = Chamber{-500e-6, 2600e-6, -1000e-6, 1000e-6};
  Plant plant(s, 10.0);
  for (int cell = 0; cell < 8; ++cell) {
    plant.Reset(DrawPlantCell(s, 5, cell), FieldVector(500, 0));
    double wall = -1.0;  // when the cell leaves the chamber
    while (plant.status() == Plant::Status::kRunning && plant.time() < 8.0) {
      plant.Step(FieldVector(500, 0));
      if (wall < 0.0 && plant.state()[FullDynamics::kX] > 2600e-6) wall = plant.time();
    }
    EXPECT_EQ(plant.status(), Plant::Status::kSucceeded) << cell;
    ASSERT_GT(wall, 0.0) << "the cell must reach the wall before the judge decides";
    EXPECT_LT(plant.decided_time(), wall) << cell;
  }
  s.chamber->y_min = -200e-6;  // the path weaves by ±350 µm: out before it reaches the disc
  s.chamber->y_max = 200e-6;
  Plant walled(s, 10.0);
  for (int cell = 0; cell < 8; ++cell) {
    walled.Reset(DrawPlantCell(s, 5, cell), FieldVector(500, 0));
    while (walled.status() == Plant::Status::kRunning && walled.time() < 8.0)
      walled.Step(FieldVector(500, 0));
    EXPECT_EQ(walled.status(), Plant::Status::kChamber) << cell;
  }
}

TEST(Plant, StepAndResetDoNotAllocate) {
  Scenario s = ParseScenario(R"(start: {x_um: 0, y_um: 0, heading_deg: 0}
waypoints: [{x_um: 1000, y_um: 0, radius_um: 25, heading_deg: 0}]
)",
                             "reference");  // the reference condition, with a heading window
  Plant plant(s, 5.0);
  plant.Reset(DrawPlantCell(s, 1, 0));
  const PlantCell cell = DrawPlantCell(s, 1, 1);
  const long before = galvaplan::testing::AllocationCount();
  plant.Reset(cell);
  for (int k = 0; k < 3000; ++k)
    plant.Step(FieldVector(500, 100));
  EXPECT_EQ(galvaplan::testing::AllocationCount(), before);
}

TEST(PlantOptions, BadValuesNameTheirKey) {
  for (const char* bad :
       {"camera_hz: -1", "camera_hz: .nan", "mismatch_fraction: 0.7", "camera_latency_ms: -2",
        "actuator_hz: 0", "sway: spiral", "angle_noise_deg: 400", "camera_hz: 2000"}) {
    const std::string text = std::string(R"(start: {x_um: 0, y_um: 0, heading_deg: 0}
waypoints: [{x_um: 1000, y_um: 0}]
plant: {)") + bad + "}\n";
    const std::string key =
        std::string("plant.") + std::string(bad).substr(0, std::string(bad).find(':'));
    try {
      ParseScenario(text, "bad.yaml");
      ADD_FAILURE() << bad;
    } catch (const ScenarioError& e) {
      EXPECT_NE(std::string(e.what()).find("bad.yaml:3: " + key), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(ParseScenario(R"(start: {x_um: 0, y_um: 0, heading_deg: 0}
waypoints: [{x_um: 1000, y_um: 0}]
plant: {camera_fps: 10}
)",
                             "bad.yaml"),
               ScenarioError);
}

}  // namespace
}  // namespace galvaplan::model
