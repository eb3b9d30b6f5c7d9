// Verification of schedules against scenarios.
#include "galvaplan/model/verification.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "galvaplan/model/integrators.hpp"
#include "galvaplan/model/route_judge.hpp"
#include "galvaplan/model/scenario_reader.hpp"

namespace galvaplan::model {
namespace {

constexpr double kMicron = 1e-6;
constexpr double kDeg = std::numbers::pi / 180.0;

Scenario Straight() {
  return ParseScenario(R"(start: {x_um: 0, y_um: 0, heading_deg: 0}
field: {max_V_per_cm: 5.0, min_V_per_cm: 0.5}
waypoints:
  - {x_um: 1000, y_um: 0, radius_um: 25}
max_duration_s: 10
)",
                       "straight");
}

FieldSchedule Along(double ex_v_per_cm, double ey_v_per_cm, double t_end) {
  const FieldVector e(100 * ex_v_per_cm, 100 * ey_v_per_cm);
  return FieldSchedule({{0.0, e}, {t_end, e}});
}

TEST(Verification, StraightRunReachesTheWaypointWhenTheHandDerivationSays) {
  const Scenario s = Straight();
  const VerificationReport r = VerifySchedule(s, Along(5, 0, 2.0));
  EXPECT_TRUE(r.passed) << r.FullReport();
  ASSERT_EQ(r.waypoints.size(), 1u);
  EXPECT_TRUE(r.waypoints[0].reached);
  // From rest, X(t) = v (t − (1 − e^{−kt})/k) with v = 2 v0 at 5 V/cm: the disc edge 975 µm is
  // reached at 975 µm / v + M/D (the exponential is long gone).
  const double v = 2.0 * s.cell.RegularSpeed();
  const double expected = 975e-6 / v + s.cell.TranslationalRelaxationTime();
  EXPECT_NEAR(r.waypoints[0].time, expected, 1e-6);  // chord interpolation of 1 ms samples
  EXPECT_EQ(r.waypoints[0].miss, 0.0);
  EXPECT_TRUE(r.violations.empty());
  EXPECT_EQ(r.trajectory.times.size(), 2001u);
}

TEST(Verification, AWrongScheduleMissesByTheClosestApproach) {
  const Scenario s = Straight();
  const VerificationReport r = VerifySchedule(s, Along(0, 5, 2.0));  // field along +Y
  EXPECT_FALSE(r.passed);
  EXPECT_FALSE(r.waypoints[0].reached);
  EXPECT_GT(r.waypoints[0].closest, 500 * kMicron);
  EXPECT_NEAR(r.waypoints[0].miss, r.waypoints[0].closest - 25 * kMicron, 1e-12);
  EXPECT_EQ(r.max_miss, r.waypoints[0].miss);
}

TEST(Verification, AStepFailsUnderTheDefaultRateLimitAndPassesUnlimited) {
  Scenario s = Straight();
  // 5 V/cm along +X, then a jump to 4 V/cm (still toward the waypoint) at 0.5 s.
  const FieldSchedule step({{0.0, FieldVector(500, 0)},
                            {0.5, FieldVector(500, 0)},
                            {0.5, FieldVector(400, 0)},
                            {2.5, FieldVector(400, 0)}});
  const VerificationReport strict = VerifySchedule(s, step);
  EXPECT_FALSE(strict.passed);
  ASSERT_EQ(strict.violations.size(), 1u);
  EXPECT_EQ(strict.violations[0].kind, Violation::Kind::kRate);
  EXPECT_TRUE(std::isinf(strict.peak_rate));
  EXPECT_DOUBLE_EQ(strict.peak_rate_time, 0.5);
  EXPECT_NE(strict.violations[0].message.find("unlimited"), std::string::npos);
  s.field.max_rate.reset();
  EXPECT_TRUE(VerifySchedule(s, step).passed);
}

TEST(Verification, ReportsTheLargestFiniteRateAndWhere) {
  Scenario s = Straight();
  // 5 → 3 V/cm over 0.04 s: 50 V/cm/s, twice the 25 V/cm/s default.
  const FieldSchedule ramp({{0.0, FieldVector(500, 0)},
                            {0.3, FieldVector(500, 0)},
                            {0.34, FieldVector(300, 0)},
                            {3.0, FieldVector(300, 0)}});
  const VerificationReport r = VerifySchedule(s, ramp);
  EXPECT_NEAR(r.peak_rate, 5000.0, 1e-6);  // V/m/s
  EXPECT_DOUBLE_EQ(r.peak_rate_time, 0.3);
  ASSERT_FALSE(r.violations.empty());
  EXPECT_EQ(r.violations[0].kind, Violation::Kind::kRate);
  s.field.max_rate = 6000.0;
  EXPECT_TRUE(VerifySchedule(s, ramp).passed);
}

TEST(Verification, FieldMagnitudeBounds) {
  Scenario s = Straight();
  const VerificationReport above = VerifySchedule(s, Along(5.5, 0, 2.0));
  ASSERT_FALSE(above.violations.empty());
  EXPECT_EQ(above.violations[0].kind, Violation::Kind::kFieldAboveMax);
  // A reversal through zero passes weak fields while on: below E_min.
  s.field.max_rate.reset();
  const FieldSchedule through_zero(
      {{0.0, FieldVector(500, 0)}, {1.0, FieldVector(-500, 0)}, {2.0, FieldVector(-500, 0)}});
  const VerificationReport below = VerifySchedule(s, through_zero);
  bool found = false;
  for (const Violation& v : below.violations) {
    if (v.kind == Violation::Kind::kFieldBelowMin) {
      found = true;
      EXPECT_NEAR(v.time, 0.5, 1e-12);
      EXPECT_NEAR(v.value, 0.0, 1e-9);
    }
  }
  EXPECT_TRUE(found);
  // The field exactly off (regular state) is allowed: the cell swims straight at v0.
  const VerificationReport off = VerifySchedule(s, Along(0, 0, 4.0));
  EXPECT_TRUE(off.passed) << off.FullReport();
}

TEST(Verification, ObstacleEnteredAlongThePathIsReported) {
  Scenario s = Straight();
  s.obstacles.push_back({Eigen::Vector2d(500e-6, 10e-6), 50e-6});
  const VerificationReport r = VerifySchedule(s, Along(5, 0, 2.0));
  EXPECT_FALSE(r.passed);
  ASSERT_EQ(r.violations.size(), 1u);
  EXPECT_EQ(r.violations[0].kind, Violation::Kind::kObstacle);
  // Enters where the line y = 0 meets the disc: x = 500 − √(50² − 10²) µm.
  const double x_in = (500.0 - std::sqrt(2400.0)) * 1e-6;
  EXPECT_NEAR(r.violations[0].time,
              x_in / (2 * s.cell.RegularSpeed()) + s.cell.TranslationalRelaxationTime(), 2e-6);
  EXPECT_NEAR(r.violations[0].value, 40e-6, 1e-9);  // the deepest point: 50 − 10 µm
}

TEST(Verification, GrazingAnObstacleBetweenSamplesIsCaught) {
  // The disc reaches 1 nm across the path: a chord of 2√(2·30·0.001) = 0.49 µm, shorter than
  // the 0.8 µm between samples, so both samples beside it can lie outside the disc.
  Scenario s = Straight();
  s.obstacles.push_back({Eigen::Vector2d(500e-6, 29.999e-6), 30e-6});
  const VerificationReport r = VerifySchedule(s, Along(5, 0, 2.0));
  ASSERT_EQ(r.violations.size(), 1u);
  EXPECT_NEAR(r.violations[0].value, 1e-9, 1e-12);
}

TEST(Verification, LeavingTheChamberIsReported) {
  Scenario s = Straight();
  s.chamber = Chamber{-100e-6, 2000e-6, -50e-6, 50e-6};
  const VerificationReport r = VerifySchedule(s, Along(5, 5, 2.0));  // drifts to +Y
  bool chamber = false;
  for (const Violation& v : r.violations)
    chamber = chamber || v.kind == Violation::Kind::kChamber;
  EXPECT_TRUE(chamber) << r.FullReport();
}

TEST(Verification, WaypointsCountOnlyInOrder) {
  Scenario s = Straight();
  // The path passes 500 µm first, but the list asks for 1000 µm first, then 500 µm.
  s.waypoints = {Waypoint{Eigen::Vector2d(1000e-6, 0), 25e-6, std::nullopt, 0.3},
                 Waypoint{Eigen::Vector2d(500e-6, 0), 25e-6, std::nullopt, 0.3}};
  const VerificationReport r = VerifySchedule(s, Along(5, 0, 2.0));
  EXPECT_TRUE(r.waypoints[0].reached);
  EXPECT_FALSE(r.waypoints[1].reached);
  EXPECT_FALSE(r.passed);
}

TEST(Verification, HeadingWindowMustHoldWhenReached) {
  Scenario s = Straight();
  s.waypoints[0].heading = 90 * kDeg;
  s.waypoints[0].heading_tolerance = 10 * kDeg;
  EXPECT_FALSE(VerifySchedule(s, Along(5, 0, 2.0)).waypoints[0].reached);
  s.waypoints[0].heading = 5 * kDeg;
  EXPECT_TRUE(VerifySchedule(s, Along(5, 0, 2.0)).waypoints[0].reached);
}

TEST(Verification, ScheduleLongerThanMaxDurationIsReported) {
  Scenario s = Straight();
  s.max_duration = 1.5;
  const VerificationReport r = VerifySchedule(s, Along(5, 0, 2.0));
  ASSERT_FALSE(r.violations.empty());
  EXPECT_EQ(r.violations[0].kind, Violation::Kind::kDuration);
}

TEST(Verification, MonteCarloFractionIsReproducible) {
  const Scenario s = Straight();
  VerificationOptions o;
  o.monte_carlo_cells = 8;
  o.seed = 3;
  const VerificationReport a = VerifySchedule(s, Along(5, 0, 3.0), o);
  o.threads = 1;
  const VerificationReport b = VerifySchedule(s, Along(5, 0, 3.0), o);
  ASSERT_TRUE(a.monte_carlo_success.has_value());
  EXPECT_EQ(*a.monte_carlo_success, *b.monte_carlo_success);
  EXPECT_GE(*a.monte_carlo_success, 0.0);
  EXPECT_LE(*a.monte_carlo_success, 1.0);
  EXPECT_EQ(a.monte_carlo_cells, 8);
}

TEST(Verification, MonteCarloCountsAnObstacleTouchAsAFailure) {
  // Without sway or noise every Monte-Carlo cell swims the nominal path: it reaches the waypoint
  // but crosses the obstacle, so none succeeds.
  Scenario s = Straight();
  s.obstacles.push_back({Eigen::Vector2d(500e-6, 10e-6), 50e-6});
  VerificationOptions o;
  o.monte_carlo_cells = 4;
  o.sway.spiral = false;
  o.sway.noise_magnitude = 0.0;
  const VerificationReport r = VerifySchedule(s, Along(5, 0, 2.0), o);
  EXPECT_TRUE(r.waypoints[0].reached);
  ASSERT_TRUE(r.monte_carlo_success.has_value());
  EXPECT_EQ(*r.monte_carlo_success, 0.0);
  // The same cells without the obstacle all succeed, and so would those leaving no chamber.
  s.obstacles.clear();
  EXPECT_EQ(*VerifySchedule(s, Along(5, 0, 2.0), o).monte_carlo_success, 1.0);
  s.chamber = Chamber{-100e-6, 600e-6, -50e-6, 50e-6};  // the cell leaves at x = 600 µm
  s.waypoints[0].position = Eigen::Vector2d(500e-6, 0);
  EXPECT_EQ(*VerifySchedule(s, Along(5, 0, 2.0), o).monte_carlo_success, 0.0);
}

TEST(Verification, WaypointsAfterTheFirstMissAreNotAttempted) {
  Scenario s = Straight();
  s.waypoints = {Waypoint{Eigen::Vector2d(1000e-6, 500e-6), 25e-6, std::nullopt, 0.3},
                 Waypoint{Eigen::Vector2d(500e-6, 0), 25e-6, std::nullopt, 0.3}};
  const VerificationReport r = VerifySchedule(s, Along(5, 0, 2.0));
  EXPECT_TRUE(r.waypoints[0].attempted);
  EXPECT_FALSE(r.waypoints[0].reached);
  EXPECT_NEAR(r.waypoints[0].miss, 475e-6, 1e-9);  // the path y = 0 passes 500 µm below it
  EXPECT_FALSE(r.waypoints[1].attempted);          // the path crosses it, but out of order
  EXPECT_NE(r.FullReport().find("not attempted"), std::string::npos);
}

}  // namespace
}  // namespace galvaplan::model

namespace galvaplan::model {
namespace {

// A long schedule is judged in 60 s segments and only a thinned path is kept: the judgement
// equals one simulation of the whole schedule judged sample by sample (an independent run of
// the same integrator), and the report holds at most ~2e5 samples.
TEST(Verification, LongSchedulesAreJudgedInSegmentsWithoutStoringEverySample) {
  Scenario s = ParseScenario(R"(start: {x_um: 0, y_um: 0, heading_deg: 90}
waypoints:
  - {x_um: 0, y_um: 2000, radius_um: 30}
  - {x_um: 60000, y_um: 2000, radius_um: 30}
)",
                             "long");
  // Turn toward +X, then swim 60 mm: about 75 s of schedule at 5 V/cm (past a segment boundary).
  const FieldSchedule schedule({{0.0, FieldVector(0, 500)},
                                {2.5, FieldVector(0, 500)},
                                {2.5, FieldVector(500, 0)},
                                {400.0, FieldVector(500, 0)}});
  s.field.max_rate.reset();
  const VerificationReport r = VerifySchedule(s, schedule);

  const ExponentialIntegrator sim(FullDynamics(s.cell), {1e-3});
  SimulationOptions so;
  so.duration = schedule.Duration();
  so.output_interval = 1e-3;
  const auto whole = sim.Simulate(InitialFullState(s), schedule, so);
  WaypointSequence sequence(s.waypoints);
  for (std::size_t i = 0; i < whole.times.size(); ++i)
    sequence.Add(whole.times[i], PoseOf(whole.states[i]));
  ASSERT_EQ(r.waypoints.size(), 2u);
  for (std::size_t k = 0; k < 2; ++k) {
    EXPECT_EQ(r.waypoints[k].reached, sequence.results()[k].reached) << k;
    // Splitting the integration at 60 s moves the path by round-off only.
    EXPECT_NEAR(r.waypoints[k].time, sequence.results()[k].time, 1e-6) << k;
    EXPECT_NEAR(r.waypoints[k].closest, sequence.results()[k].closest, 1e-9) << k;
  }
  EXPECT_LE(r.trajectory.times.size(), 200002u);
  EXPECT_DOUBLE_EQ(r.trajectory.times.back(), schedule.Duration());
  // The end state agrees with the one-shot run (positions to 1 nm).
  EXPECT_NEAR(r.trajectory.states.back()[0], whole.final_state[0], 1e-9);
  EXPECT_NEAR(r.trajectory.states.back()[1], whole.final_state[1], 1e-9);
}

}  // namespace
}  // namespace galvaplan::model
