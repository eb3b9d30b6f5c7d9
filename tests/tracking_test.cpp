// The state estimator, the tracking controller and the receding-horizon controller.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <random>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "allocation_counter.hpp"
#include "galvaplan/control/baselines.hpp"
#include "galvaplan/control/closed_loop.hpp"
#include "galvaplan/control/controllers.hpp"
#include "galvaplan/control/receding_horizon.hpp"
#include "galvaplan/control/state_estimator.hpp"
#include "galvaplan/control/tracking.hpp"
#include "galvaplan/model/dynamics.hpp"
#include "galvaplan/model/field.hpp"
#include "galvaplan/model/integrators.hpp"
#include "galvaplan/model/plant.hpp"
#include "galvaplan/model/route_judge.hpp"
#include "galvaplan/model/scenario_reader.hpp"
#include "galvaplan/model/verification.hpp"
#include "galvaplan/optimal_control/collocation.hpp"
#include "galvaplan/planners/pipeline.hpp"
#include "test_support.hpp"

#ifndef GALVAPLAN_SOURCE_DIR
#define GALVAPLAN_SOURCE_DIR "."
#endif

namespace galvaplan::control {
namespace {

using model::FieldVector;
using model::Scenario;

constexpr double kPi = std::numbers::pi;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
const Measurement kProbe{};  // for noexcept checks

Scenario Example(const std::string& name, const std::string& plant = "") {
  Scenario s = model::ReadScenarioFile(std::string(GALVAPLAN_SOURCE_DIR) + "/examples/scenarios/" +
                                       name + ".yaml");
  if (!plant.empty())
    s.plant =
        model::ParseScenario(
            "start: {x_um: 0, y_um: 0, heading_deg: 0}\nwaypoints: [{x_um: 1, y_um: 0}]\n" + plant,
            "plant")
            .plant;
  return s;
}

ControlContext ContextFor(const Scenario& s) {
  return PlantContext(s);
}

// The plan a tracker follows: planned on TrackingScenario (which the tests check is plannable).
model::FieldSchedule TrackingPlan(const Scenario& s, const TrackingReserve& reserve = {}) {
  const planners::PlanResult plan =
      planners::Plan(TrackingScenario(s, reserve), planners::PlanOptions{});
  EXPECT_TRUE(plan.summary.IsSuccess()) << plan.summary.message;
  return plan.schedule;
}

// The plan the re-planner starts from: on its own reserve (ReplanningReserve).
model::FieldSchedule ReplanningPlan(const Scenario& s) {
  return TrackingPlan(s, ReplanningReserve());
}

ControllerFactory Tracking(const Scenario& s, const model::FieldSchedule& plan) {
  TrackingController::Options o;
  o.plan_cell = TrackingScenario(s).cell;
  return [plan, o] { return std::make_unique<TrackingController>(plan, o); };
}

TEST(StateEstimator, TheJacobianMatchesFiniteDifferences) {
  const Scenario s = Example("straight");
  const ControlContext c = ContextFor(s);
  StateEstimator estimator;
  estimator.Reset(c);
  StateEstimator::State x;
  x << 1e-4, -2e-4, 0.7, 1.1, 1.05, 0.93;
  const FieldVector e(320.0, -180.0);
  const double t = 0.37;
  StateEstimator::Covariance j;
  (void)estimator.Derivative(x, e, t, &j);
  StateEstimator::Covariance* const none = nullptr;
  for (int i = 0; i < StateEstimator::kStateSize; ++i) {
    // Richardson-extrapolated central differences (test_support.hpp), scaled per coordinate.
    const double scale = i < 2 ? 1e-4 : 1.0;
    const auto column = testing::RichardsonDifference(
        [&](const StateEstimator::State& v) { return estimator.Derivative(v, e, t, none); }, x, i,
        scale);
    for (int r = 0; r < StateEstimator::kStateSize; ++r) {
      const double tol = testing::kRichardsonRelTol * (std::abs(column[r]) + 1.0);
      EXPECT_NEAR(j(r, i), column[r], tol) << "row " << r << ", column " << i;
    }
  }
}

// A swaying cell under a constant 5 V/cm, seen by the reference camera (2 µm, 2°, 100 Hz, 10 ms
// late), no mismatch: after 1.5 s the estimate is within bounds set by the camera's noise.
TEST(StateEstimator, FollowsASwayingCellWithinTheCamerasNoiseOnMostSeeds) {
  Scenario s = Example("straight", "plant: {mismatch_fraction: 0}\n");
  s.max_duration = 10.0;
  const ControlContext c = ContextFor(s);
  constexpr int kSeeds = 20;
  // Bounds: the camera's 2 µm / 2° per frame, averaged over ~10 frames by the filter and
  // predicted 10 ms ahead: RMS within 2 µm and 2° of the truth; the sway's mean axis (which
  // needs the phase) within 4°.
  constexpr double kPositionRms = 2e-6, kBodyRms = 2.0 * kPi / 180, kMeanAxisRms = 4.0 * kPi / 180;
  int good = 0;
  for (int seed = 1; seed <= kSeeds; ++seed) {
    model::Plant plant(s, 4.0);
    plant.Reset(model::DrawPlantCell(s, static_cast<std::uint64_t>(seed), 0));
    StateEstimator estimator;
    estimator.Reset(c);
    double sp = 0, sb = 0, sm = 0;
    int n = 0;
    for (int k = 0; k < 3000; ++k) {
      const StateEstimate& e = estimator.Update(PlantMeasurement(plant));
      const FieldVector field(500.0, 0.0);
      estimator.Applied(field);
      if (plant.time() >= 1.5) {
        const auto& q = plant.state();
        sp += (e.position - Eigen::Vector2d(q[0], q[1])).squaredNorm() / 2;
        sb += std::pow(model::WrapAngle(e.body_angle - plant.body_angle()), 2);
        sm += std::pow(model::WrapAngle(e.mean_axis - q[model::FullDynamics::kHeading]), 2);
        ++n;
      }
      plant.Step(field);
    }
    const bool ok = std::sqrt(sp / n) < kPositionRms && std::sqrt(sb / n) < kBodyRms &&
                    std::sqrt(sm / n) < kMeanAxisRms;
    good += ok ? 1 : 0;
  }
  // The phase locks on the wrong mode now and then: at least 18 of 20 seeds.
  EXPECT_GE(good, 18);
}

// The estimate's sway angle, rate and acceleration (φ̄, φ̄', φ̄'': the tracker's lead through a
// lag uses φ̄'') are the model's spiral at the estimated phase (model::SwayPath, its own code).
TEST(StateEstimator, GivesTheSpiralsRateAndAccelerationAtItsPhase) {
  const Scenario s = Example("straight");
  const ControlContext c = ContextFor(s);
  ASSERT_TRUE(c.sway.has_value());
  model::Plant plant(s, 2.0);
  plant.Reset(model::DrawPlantCell(s, 3, 0));
  StateEstimator estimator;
  estimator.Reset(c);
  int checked = 0;
  for (int k = 0; k < 1000; ++k) {
    const StateEstimate& e = estimator.Update(PlantMeasurement(plant));
    const FieldVector field(500.0, 0.0);
    estimator.Applied(field);
    if (e.valid && k % 50 == 0) {
      model::SwayParameters p = *c.sway;
      p.noise_magnitude = 0.0;
      p.phase = e.sway_phase;
      const model::SwayPath path(p, 0.0, 0);
      // The same closed forms evaluated by two pieces of code: agreement to rounding.
      constexpr double kClosedFormTol = 1e-9;
      EXPECT_NEAR(e.sway_angle, path.SpiralAngle(e.time), kClosedFormTol) << "t " << e.time;
      EXPECT_NEAR(e.sway_rate, path.SpiralRate(e.time), kClosedFormTol) << "t " << e.time;
      EXPECT_NEAR(e.sway_acceleration, path.SpiralAcceleration(e.time), kClosedFormTol)
          << "t " << e.time;
      ++checked;
    }
    plant.Step(field);
  }
  EXPECT_GT(checked, 10);
}

// What the estimator's scale priors are chosen against (StateEstimator::Options): the cells the
// reference condition draws (β, f0n, 2L, 2R each × U[0.9, 1.1]), each one's speed and turn rate
// over the nominal cell's under 3 V/cm at field angles of 10–60° off the axis, where the plans
// keep the field. The speed ratio spreads like the mismatch (σ ≈ 0.1: f0n alone gives
// 0.1/√3 ≈ 0.058, the shape the rest), the turn ratio twice as wide, because the torque and the
// rotational drag both depend on the shape: the default k_v prior (0.1) is the speed ratio's
// spread, and the k_τ prior that the torque margin is measured with (0.22) the turn ratio's.
TEST(StateEstimator, TheDrawnCellsTurnRatioSpreadsTwiceAsWideAsTheirSpeedRatio) {
  const Scenario s = Example("obstacle");
  ASSERT_EQ(s.plant.mismatch_fraction, 0.1);
  const model::OverdampedDynamics nominal(s.cell);
  constexpr int kCells = 2000;
  // The standard deviation's sampling error at 2000 cells is ~1.6 %: 10 % bounds fail only for
  // a spread that is not the one documented.
  constexpr double kSpreadTolerance = 0.1;
  // The speed ratio's spread grows from 0.084 at 10° to 0.100 at 60° (F falls off the axis).
  constexpr double kSpeedSpreadTolerance = 0.2;
  constexpr double kTorquePriorAtTheSpread = 0.22;
  const StateEstimator::Options o;
  for (const double degrees : {10.0, 30.0, 60.0}) {
    const double a = degrees * kPi / 180;
    const FieldVector field = 300.0 * FieldVector(std::cos(a), std::sin(a));
    const auto n = nominal.Rates(0.0, field);
    double sv = 0, svv = 0, st = 0, stt = 0;
    for (int i = 0; i < kCells; ++i) {
      const model::OverdampedDynamics cell(model::DrawPlantCell(s, 1, i).cell);
      const auto r = cell.Rates(0.0, field);
      const double kv = r.head<2>().norm() / n.head<2>().norm(), kt = r[2] / n[2];
      sv += kv, svv += kv * kv, st += kt, stt += kt * kt;
    }
    const double sd_v = std::sqrt((svv - sv * sv / kCells) / (kCells - 1));
    const double sd_t = std::sqrt((stt - st * st / kCells) / (kCells - 1));
    EXPECT_NEAR(sd_v / o.speed_scale_sigma, 1.0, kSpeedSpreadTolerance) << degrees << "°";
    EXPECT_NEAR(sd_t / kTorquePriorAtTheSpread, 1.0, kSpreadTolerance) << degrees << "°";
    EXPECT_GT(sd_t, 2.0 * sd_v) << degrees << "°";
  }
}

// The estimate's σ of k_τ starts at the prior (here the drawn cells' spread, 0.22) and shrinks
// as the frames of a turning cell come in, and it covers the error: 20 mismatched cells without
// sway chase a field that turns at 2 rad/s (each settles at its own lag behind it, where the torque
// balances the drag), and at 2 s each estimate of k_τ is within 3 σ of the cell's true turn ratio
// at its lag.
TEST(StateEstimator, LearnsTheTorqueScaleAndKnowsItsError) {
  const Scenario s = Example("straight", "plant: {sway: none}\n");
  const model::OverdampedDynamics nominal(s.cell);
  StateEstimator::Options o;
  o.torque_scale_sigma = 0.22;  // the drawn cells' spread (the test above)
  constexpr int kCells = 20;
  // The σ after 2 s: below a quarter of the prior (the turning frames pin k_τ to about a tenth
  // of it; the random walk alone would widen it).
  constexpr double kShrink = 0.25;
  constexpr double kConsistency = 3.0;  // a Gaussian error beyond 3 σ: 0.3 % of cells
  int covered = 0;
  for (int i = 0; i < kCells; ++i) {
    const model::PlantCell drawn = model::DrawPlantCell(s, 1, static_cast<std::uint64_t>(i));
    const model::OverdampedDynamics truth(drawn.cell);
    model::Plant plant(s, 3.0);
    plant.Reset(drawn);
    StateEstimator estimator;
    estimator.Reset(ContextFor(s), o);
    double first_sigma = kNaN;
    FieldVector field = FieldVector::Zero();
    for (int k = 0; k < 2000; ++k) {
      const StateEstimate& e = estimator.Update(PlantMeasurement(plant));
      if (e.valid && std::isnan(first_sigma)) first_sigma = e.torque_scale_sigma;
      const double angle = s.start.heading + 1.0 + 2.0 * plant.time();
      field = 400.0 * FieldVector(std::cos(angle), std::sin(angle));
      estimator.Applied(field);
      plant.Step(field);
    }
    const StateEstimate& e = estimator.estimate();
    const double heading = plant.state()[model::FullDynamics::kHeading];
    const double true_scale = truth.Rates(heading, field)[2] / nominal.Rates(heading, field)[2];
    EXPECT_NEAR(first_sigma, o.torque_scale_sigma, 0.01 * o.torque_scale_sigma) << "cell " << i;
    EXPECT_LT(e.torque_scale_sigma, kShrink * o.torque_scale_sigma) << "cell " << i;
    covered += std::abs(e.torque_scale - true_scale) < kConsistency * e.torque_scale_sigma;
  }
  EXPECT_GE(covered, kCells - 1);
}

// The estimator's two scales as a cell: at every heading and field the cell EstimatedCell gives
// swims k_v times as fast and turns k_τ times as fast as the nominal one (the estimator's model,
// Eqs. 8–9 scaled); scales past [0.5, 2] or not finite are clamped or ignored.
TEST(EstimatedCell, SwimsAndTurnsByTheEstimatorsScales) {
  const model::CellParameters nominal = model::CellParameters::TableOne();
  const model::OverdampedDynamics base(nominal);
  // The rates are products of the same closed forms: only rounding separates them.
  constexpr double kRoundoff = 1e-12;
  for (const auto& [kv, kt] : {std::pair{0.9, 1.1}, std::pair{1.15, 0.85}, std::pair{1.0, 1.0}}) {
    const model::OverdampedDynamics scaled(EstimatedCell(nominal, kv, kt));
    for (double heading : {0.0, 0.7, 2.0, -2.9}) {
      for (const FieldVector& field : {FieldVector(500.0, 0.0), FieldVector(-120.0, 260.0)}) {
        const auto a = base.Rates(heading, field), b = scaled.Rates(heading, field);
        EXPECT_NEAR(b.head<2>().norm(), kv * a.head<2>().norm(), kRoundoff * a.head<2>().norm());
        EXPECT_NEAR(b[2], kt * a[2], kRoundoff * std::abs(a[2]) + 1e-15);
      }
    }
  }
  const model::CellParameters wild = EstimatedCell(nominal, 5.0, 0.1);
  EXPECT_DOUBLE_EQ(wild.f0n, 2.0 * nominal.f0n);
  EXPECT_DOUBLE_EQ(wild.delta, nominal.delta * 2.0 / 0.5);
  const model::CellParameters lost = EstimatedCell(nominal, kNaN, kNaN);
  EXPECT_EQ(lost.f0n, nominal.f0n);
  EXPECT_EQ(lost.delta, nominal.delta);
}

// Stepping the bank between frames moves work off the frame's tick; the estimate must be the
// one the bank gives when it takes all the steps on the frame's arrival, bit for bit: with the
// reference camera, with the rig's response lag (the lag's state is stepped too), and with a
// 30 Hz camera 3 ms late (long gaps between frames, a short lag). Between frames the bank
// stands at the newest moment a frame still to come can have been taken; one step further and
// that frame would be missed.
TEST(StateEstimator, StepsBetweenFramesWithoutChangingTheEstimate) {
  for (const char* plant :
       {"", "plant: {response_lag_ms: 100}\n", "plant: {camera_hz: 30, camera_latency_ms: 3}\n"}) {
    const Scenario s = Example("turn90", plant);
    StateEstimator spread, at_frames;
    StateEstimator::Options o;
    spread.Reset(ContextFor(s), o);
    o.step_between_frames = false;
    at_frames.Reset(ContextFor(s), o);
    model::Plant p(s, 3.0);
    p.Reset(model::DrawPlantCell(s, 4, 0), s.start_field);
    int compared = 0;
    for (int k = 0; k < 2500 && p.status() == model::Plant::Status::kRunning; ++k) {
      const Measurement m = PlantMeasurement(p);
      const StateEstimate a = spread.Update(m);
      const StateEstimate b = at_frames.Update(m);
      ASSERT_EQ(a.valid, b.valid) << "tick " << k;
      if (a.valid) {
        ASSERT_EQ(a.position, b.position) << "tick " << k;
        ASSERT_EQ(a.body_angle, b.body_angle) << "tick " << k;
        ASSERT_EQ(a.sway_phase, b.sway_phase) << "tick " << k;
        ASSERT_EQ(a.phase_confidence, b.phase_confidence) << "tick " << k;
        ASSERT_EQ(a.acting_field, b.acting_field) << "tick " << k;
        ++compared;
      }
      // A field that turns, so that a step taken with the wrong tick's field would show.
      const double angle = 0.002 * k;
      const FieldVector e = 400.0 * FieldVector(std::cos(angle), std::sin(angle));
      spread.Applied(e);
      at_frames.Applied(e);
      p.Step(e);
    }
    EXPECT_GT(compared, 2000) << plant;
  }
}

TEST(StateEstimator, UpdateNeitherAllocatesNorThrows) {
  const Scenario s = Example("straight");
  const ControlContext c = ContextFor(s);
  StateEstimator estimator;
  estimator.Reset(c);
  model::Plant plant(s, 3.0);
  plant.Reset(model::DrawPlantCell(s, 1, 0));
  const long before = testing::AllocationCount();
  for (int k = 0; k < 2000; ++k) {
    static_assert(noexcept(estimator.Update(kProbe)));
    (void)estimator.Update(PlantMeasurement(plant));
    estimator.Applied(FieldVector(0.0, 400.0));
    plant.Step(FieldVector(0.0, 400.0));
  }
  EXPECT_EQ(testing::AllocationCount(), before);
}

// With field_off_until_first_frame and a free start the field is off until the first frame
// arrives (10 ms late), then switched on whole; without it the plan's field is played at once.
TEST(TrackingController, CanKeepTheFieldOffUntilTheFirstFrame) {
  const Scenario s = Example("turn90");
  const model::FieldSchedule plan = TrackingPlan(s);
  for (bool off : {true, false}) {
    TrackingController::Options o;
    o.plan_cell = TrackingScenario(s).cell;
    o.field_off_until_first_frame = off;
    TrackingController tc(plan, o);
    tc.Reset(ContextFor(s));
    model::Plant plant(s, 1.0);
    plant.Reset(model::DrawPlantCell(s, 1, 0));
    FieldVector first_on = FieldVector::Zero();
    int off_ticks = 0;
    for (int k = 0; k < 30; ++k) {
      const Measurement m = PlantMeasurement(plant);
      const FieldVector e = tc.Update(m);
      if (e.isZero()) {
        ++off_ticks;
        EXPECT_FALSE(m.valid) << "the field is off only before the first frame";
      } else if (first_on.isZero()) {
        first_on = e;
        if (off) {
          EXPECT_TRUE(m.valid);
        }
      }
      plant.Step(e);
    }
    if (off) {
      EXPECT_EQ(off_ticks, 10);  // the first frame, taken at t = 0, arrives at 10 ms
      EXPECT_GT(first_on.norm(), s.field.min_magnitude) << "switched on whole";
    } else {
      EXPECT_EQ(off_ticks, 0);
      EXPECT_LT((first_on - plan.FieldAt(0.0)).norm(), 1e-9);
    }
    EXPECT_EQ(plant.clipped_ticks(), 0);
  }
}

// Through a response lag the tracker knows the field the cell acts on from its own commands: the
// plant's, tick by tick (the same exact rule over a held tick: round-off only), with its lead and
// without.
TEST(TrackingController, KnowsTheActingFieldThroughTheLag) {
  Scenario s = Example("turn90");
  s.plant.response_lag = 0.3;
  const model::FieldSchedule plan = TrackingPlan(s);
  TrackingController::Options o;
  o.plan_cell = TrackingScenario(s).cell;
  for (double settling : {0.05, 0.0}) {
    o.lag_settling_time = settling;
    TrackingController tc(plan, o);
    tc.Reset(ContextFor(s));
    model::Plant plant(s, 2.0);
    plant.Reset(model::DrawPlantCell(s, 2, 0));
    double worst = 0.0;
    for (int k = 0; k < 1500 && plant.status() == model::Plant::Status::kRunning; ++k) {
      const FieldVector before = plant.acting_field();
      const FieldVector e = tc.Update(PlantMeasurement(plant));
      worst = std::max(worst, (tc.acting_field() - before).norm());
      plant.Step(e);
    }
    constexpr double kRoundOff = 1e-9;  // V/m, of fields of ~500 V/m over 1500 ticks
    EXPECT_LT(worst, kRoundOff) << "settling " << settling;
    EXPECT_EQ(plant.clipped_ticks(), 0);
  }
}

TEST(TrackingController, InvertsTheTorqueUpToItsPeak) {
  const Scenario s = Example("straight");
  TrackingController tc(model::FieldSchedule::Constant(FieldVector(500, 0)));
  tc.Reset(ContextFor(s));
  const model::LudloffForces forces(s.cell);
  for (double m : {60.0, 250.0, 500.0}) {
    double peak = 0.0;
    for (int k = 1; k < 3600; ++k)
      peak = std::max(peak, -forces.Torque(kPi * k / 3600, m));
    for (double f : {-0.99, -0.5, -0.1, 0.0, 0.2, 0.7, 0.98}) {
      const double torque = f * peak;
      const double alpha = tc.RelativeAngleForTorque(torque, m);
      // Bisection to 2^-40 of the peak's angle.
      EXPECT_NEAR(forces.Torque(alpha, m), torque, 1e-6 * peak) << "m " << m << ", f " << f;
    }
    // Beyond the peak: the peak's angle, on the side that gives the sign.
    EXPECT_NEAR(-forces.Torque(tc.RelativeAngleForTorque(-2.0 * peak, m), m), peak, 1e-6 * peak);
    EXPECT_GT(tc.RelativeAngleForTorque(-2.0 * peak, m), 0.0);
  }
}

// A plan that holds its field behind the axis (a constant field 146° off the start heading,
// which turns the cell round toward it): on a quiet cell the tracker aims on the plan's side, at
// the mirror angle (tracking.hpp), and its commands stay on the plan's field; aimed ahead
// (follow_plans_field_side off), or with an obstacle on the straight way to the waypoint (the
// obstacle example's), the field swings round through the axis, away from the plan's.
TEST(TrackingController, AimsTheFieldOnTheSideOfTheAxisThePlanHoldsItsOn) {
  // Off for the tracker alone, on for the re-planner's tracker.
  EXPECT_FALSE(TrackingController::Options{}.follow_plans_field_side);
  EXPECT_TRUE(ReplanningTrackerOptions().follow_plans_field_side);
  const char* const kQuiet =
      "plant: {sway: none, noise_magnitude: 0, mismatch_fraction: 0, start_error_um: 0, "
      "start_error_deg: 0, position_noise_um: 0, angle_noise_deg: 0}\n";
  const double behind = kPi - 0.6;
  const FieldVector field = 400.0 * FieldVector(std::cos(behind), std::sin(behind));
  const model::FieldSchedule plan({{0.0, field}, {0.4, field}});
  for (const auto& [example, plans_side] :
       {std::pair{"straight", true}, {"straight", false}, {"obstacle", true}}) {
    const Scenario s = Example(example, kQuiet);
    TrackingController::Options o;
    o.follow_plans_field_side = plans_side;
    TrackingController tc(plan, o);
    tc.Reset(ContextFor(s));
    model::Plant plant(s, 1.0);
    plant.Reset(model::DrawPlantCell(s, 1, 0));
    double farthest = 0.0;  // from the plan's field over the first 0.2 s [V/m]
    int ahead = 0;          // commands ahead of the true axis
    for (int k = 0; k < 200; ++k) {
      const FieldVector e = tc.Update(PlantMeasurement(plant));
      farthest = std::max(farthest, (e - plan.FieldAt(plant.time())).norm());
      const double b = plant.body_angle();
      if (e.dot(FieldVector(std::cos(b), std::sin(b))) > 0.0) ++ahead;
      plant.Step(e);
    }
    EXPECT_EQ(plant.clipped_ticks(), 0) << example;
    if (plans_side && std::string(example) == "straight") {
      // The plan's own model against the plant's (the full model of the same cell), the
      // camera's 10 ms latency predicted over: the feedback's corrections, under 5 % of |E|
      // (seen: 0.6 %).
      EXPECT_LT(farthest, 0.05 * 400.0);
      EXPECT_EQ(ahead, 0);
    } else {
      EXPECT_GT(farthest, 0.5 * 400.0) << example << ": the field swings round to the front";
      EXPECT_GT(ahead, 50) << example;  // seen: 84 of the 200 ticks on straight
    }
  }
}

// The blind start's test against the model itself: for each extreme start axis b within 90° of
// the route, the turn rate the overdamped model gives under the field (OverdampedDynamics::Rates,
// the torque of Eq. 5 over the drag) against the turn toward the route. Random headings, sway
// extremes, chords and fields (seeded); cases within 1e-3 rad of a boundary (the field along
// the axis, the route at 90° or straight ahead) are skipped, where either answer is right.
TEST(FieldTurnsAStartAwayFromRoute, AgreesWithTheModelsTurnAtTheSwaysExtremes) {
  const model::OverdampedDynamics dyn(Example("straight").cell);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> angle(-kPi, kPi), extreme(0.0, 1.2), mag(50.0, 500.0);
  int checked = 0, away = 0;
  for (int k = 0; k < 2000; ++k) {
    const double heading = angle(rng), delta = extreme(rng), chord = angle(rng), psi = angle(rng);
    const FieldVector field = mag(rng) * FieldVector(std::cos(psi), std::sin(psi));
    bool expected = false, boundary = false;
    for (const double b : {heading - delta, heading + delta}) {
      const double need = model::WrapAngle(chord - b);
      const double turn = dyn.Rates(b, field)[2];
      if (std::abs(std::sin(psi - b)) < 1e-3 || std::abs(std::abs(need) - kPi / 2) < 1e-3 ||
          std::abs(need) < 1e-3)
        boundary = true;
      if (std::abs(need) < kPi / 2 && need * turn < 0.0) expected = true;
    }
    if (boundary) continue;
    ++checked;
    away += expected;
    EXPECT_EQ(FieldTurnsAStartAwayFromRoute(heading, delta, chord, field), expected)
        << "heading " << heading << ", extreme " << delta << ", chord " << chord << ", psi " << psi;
  }
  EXPECT_GT(checked, 1900);
  EXPECT_GT(away, 200);  // both answers are exercised
  EXPECT_LT(away, checked - 200);
  EXPECT_FALSE(FieldTurnsAStartAwayFromRoute(0.0, 1.0, 0.5, FieldVector::Zero()));
  // The paper's sway: the axis up to arctan(ω V_Ȳ / V_X̄) = arctan 2 = 63.4° off the mean one.
  EXPECT_NEAR(SwayExtremeAngle(model::SwayParameters{}), std::atan(2.0), 1e-15);
  model::SwayParameters none;
  none.spiral = false;
  EXPECT_EQ(SwayExtremeAngle(none), 0.0);
}

// Before the first frame: on straight the re-planner's first plan opens with its field across
// the axis (for speed, Eq. 6), which turns one of the sway's extreme start axes further off the
// route; the blind field is then aimed along the route — from the start toward the waypoint
// 1 mm ahead, within the plan's weave of it — at the plan's magnitude. On turn90 the plan's
// first field turns the extreme that must turn (+63°) toward the route (the other lies more
// than 90° from it) and is played as it is; with blind_field_along_route off it always is.
TEST(TrackingController, AimsTheBlindFieldAlongTheRouteWhereThePlansWouldTurnAStartAway) {
  // Off for the tracker alone, on for the re-planner's tracker.
  EXPECT_FALSE(TrackingController::Options{}.blind_field_along_route);
  EXPECT_TRUE(ReplanningTrackerOptions().blind_field_along_route);
  for (const auto& [example, along] :
       {std::pair{"straight", true}, {"straight", false}, {"turn90", true}}) {
    const Scenario s = Example(example);
    const model::FieldSchedule plan = ReplanningPlan(s);
    const ControlContext context = ContextFor(s);
    ASSERT_TRUE(context.sway.has_value());
    TrackingController::Options o;
    o.blind_field_along_route = along;
    TrackingController tc(plan, o);
    tc.Reset(context);
    model::Plant plant(s, 1.0);
    plant.Reset(model::DrawPlantCell(s, 1, 0));
    const FieldVector first = plan.FieldAt(0.0);
    const FieldVector e = tc.Update(PlantMeasurement(plant));  // t = 0: no frame yet
    const bool turns_away =
        FieldTurnsAStartAwayFromRoute(s.start.heading, SwayExtremeAngle(*context.sway),
                                      std::atan2(s.waypoints[0].position.y() - s.start.y,
                                                 s.waypoints[0].position.x() - s.start.x),
                                      first);
    if (std::string(example) == "straight") {
      EXPECT_TRUE(turns_away) << "the plan's field turns an extreme away from the waypoint";
    } else {
      EXPECT_FALSE(turns_away);
    }
    if (along && turns_away) {
      EXPECT_NEAR(e.norm(), first.norm(), 1e-9 * first.norm());
      // The route's chord: within the plan's weave (±110 µm at 0.4 mm) of the waypoint's bearing.
      EXPECT_LT(std::abs(std::atan2(e.y(), e.x())), 0.15) << example;
      EXPECT_GT((e - first).norm(), 0.5 * first.norm());
    } else {
      EXPECT_EQ(e, first) << example;
    }
  }
}

TEST(ReferencePath, FollowsTheNominalModelAndItsGainsStabilizeTheErrorModel) {
  const Scenario s = Example("turn90");
  const model::FieldSchedule plan = TrackingPlan(s);
  ReferencePath ref;
  ref.Build(s.cell, s.start, plan, 2e-3, 1.0, {});
  // An independent integration: the overdamped model by Euler at 1 µs (error O(h) ~ 1e-3 µm).
  const model::OverdampedDynamics dyn(s.cell);
  model::OverdampedDynamics::State x(s.start.x, s.start.y, s.start.heading);
  const double h = 1e-6;
  std::size_t hint = 0;
  for (double t = 0.0; t < plan.Duration() - 0.5 * h; t += h)
    x += h * dyn.Derivative(x, plan.FieldAt(t, &hint));
  const auto& end = ref.samples()[ref.plan_samples() - 1];
  constexpr double kPositionTol = 0.05e-6;  // RK4 at 1 ms vs Euler at 1 µs: both ≪ 0.05 µm
  EXPECT_NEAR(end.x, x[0], kPositionTol);
  EXPECT_NEAR(end.y, x[1], kPositionTol);
  EXPECT_NEAR(end.heading, x[2], 1e-6);
  // Every sample's gain makes the discretized error model A − B K stable (|eigenvalues| < 1).
  for (const auto& r : ref.samples()) {
    Eigen::Matrix2d A;
    A << 1.0, r.speed * ref.step(), 0.0, 1.0;
    const Eigen::Vector2d B(0.5 * r.speed * ref.step() * ref.step(), ref.step());
    const Eigen::Matrix2d closed = A - B * Eigen::RowVector2d(r.gain_y, r.gain_phi);
    const auto eigen = closed.eigenvalues();
    EXPECT_LT(std::abs(eigen[0]), 1.0);
    EXPECT_LT(std::abs(eigen[1]), 1.0);
  }
}

// Through a response lag the reference is the path of the field the cell acts on: against an
// independent integration with the lag as a co-state, Ė_c = (E_a − E_c)/τ, by Euler at 1 µs
// (error O(h), ≪ the tolerance), from a start whose acting field still lags the applied one.
TEST(ReferencePath, ThroughALagFollowsTheFieldTheCellActsOn) {
  const Scenario s = Example("turn90");
  const model::FieldSchedule plan = TrackingPlan(s);
  const double tau = 0.3;
  const FieldVector start_acting(100.0, -200.0);
  ReferencePath ref;
  ref.Build(s.cell, s.start, plan, 2e-3, 1.0, {}, nullptr, tau, start_acting);
  const model::OverdampedDynamics dyn(s.cell);
  model::OverdampedDynamics::State x(s.start.x, s.start.y, s.start.heading);
  FieldVector acting = start_acting;
  const double h = 1e-6;
  std::size_t hint = 0;
  double magnitude_error = 0.0;
  std::size_t next = 0;
  for (double t = 0.0; t < plan.Duration() - 0.5 * h; t += h) {
    if (next < ref.plan_samples() && ref.samples()[next].time <= t + 0.5 * h) {
      magnitude_error =
          std::max(magnitude_error, std::abs(ref.samples()[next].magnitude - acting.norm()));
      ++next;
    }
    const FieldVector applied = plan.FieldAt(t, &hint);
    x += h * dyn.Derivative(x, acting);
    acting += h * (applied - acting) / tau;
  }
  const auto& end = ref.samples()[ref.plan_samples() - 1];
  constexpr double kPositionTol = 0.05e-6;  // the model's integrator vs Euler at 1 µs
  EXPECT_NEAR(end.x, x[0], kPositionTol);
  EXPECT_NEAR(end.y, x[1], kPositionTol);
  EXPECT_NEAR(end.heading, x[2], 1e-6);
  // The samples' magnitudes are the acting field's (Euler's O(h) error: ≪ 0.01 V/m).
  EXPECT_LT(magnitude_error, 0.01);
  // And not the applied field's: the lag is seen (the start alone is 276 V/m off).
  ReferencePath unlagged;
  unlagged.Build(s.cell, s.start, plan, 2e-3, 1.0, {});
  EXPECT_GT(std::hypot(unlagged.samples()[ref.plan_samples() - 1].x - end.x,
                       unlagged.samples()[ref.plan_samples() - 1].y - end.y),
            10e-6);
}

// A plan made for the plant's lag played open loop on a quiet plant with a 300 ms lag reaches the
// waypoint on every cell; the plant's lag is its own code (exact over each held tick),
// independent of the planner's (a first-order hold). The plan made without the lag misses on
// every cell. (The scenario itself is planned: TrackingScenario's plans are for a cell that turns
// more slowly, which the open loop would miss by.)
TEST(TrackingScenario, APlanForThePlantsLagReachesTheWaypointOpenLoop) {
  Scenario s = Example("turn90",
                       "plant: {sway: none, noise_magnitude: 0, mismatch_fraction: 0, "
                       "start_error_um: 0, start_error_deg: 0}\n");
  const auto plan = [](const Scenario& scenario) {
    const planners::PlanResult r = planners::Plan(scenario, planners::PlanOptions{});
    EXPECT_TRUE(r.summary.IsSuccess()) << r.summary.message;
    return r.schedule;
  };
  const model::FieldSchedule unlagged = plan(s);
  s.plant.response_lag = 0.3;
  Scenario for_lag = s;
  for_lag.planned_response_lag = s.plant.response_lag;
  const model::FieldSchedule lagged = plan(for_lag);
  const auto open_loop = [](const model::FieldSchedule& schedule) -> ControllerFactory {
    return [schedule] { return std::make_unique<OpenLoopController>(schedule); };
  };
  ClosedLoopOptions o;
  o.cells = 4;
  const ClosedLoopSummary played = RunClosedLoop(s, open_loop(lagged), o);
  EXPECT_EQ(played.succeeded, 4) << played.BriefReport();
  EXPECT_EQ(played.clipped_ticks, 0);
  EXPECT_EQ(RunClosedLoop(s, open_loop(unlagged), o).succeeded, 0);
}

// The arrival times a re-planning controller compares plans by, against the route judge
// (chords between samples) on an independent integration every 0.1 ms.
TEST(ReferencePath, FindsWhenThePlanFirstReachesEachWaypoint) {
  const Scenario s = Example("zigzag5");
  const Scenario planned = TrackingScenario(s);
  const model::FieldSchedule plan = TrackingPlan(s);
  ReferencePath ref;
  ref.Build(planned.cell, s.start, plan, 2e-3, 1.0, {});
  EXPECT_TRUE(std::isnan(ref.arrival(0))) << "no arrival before FindArrivals";
  ref.FindArrivals(s.waypoints, 0);

  const model::OverdampedDynamics dyn(planned.cell);
  model::SimulationOptions so;
  so.duration = plan.Duration();
  so.output_interval = 1e-4;
  const auto run = model::AdaptiveIntegrator(dyn).Simulate(
      model::OverdampedDynamics::State(s.start.x, s.start.y, s.start.heading), plan, so);
  model::WaypointSequence judge(s.waypoints);
  for (std::size_t i = 0; i < run.times.size(); ++i)
    judge.Add(run.times[i], {run.states[i][0], run.states[i][1], run.states[i][2]});
  ASSERT_TRUE(judge.Complete());
  // The reference reports the first of its samples inside the disc: at most one step (2 ms)
  // after the judge's crossing, plus the judge's own sampling (0.1 ms).
  constexpr double kArrivalTol = 2e-3 + 1e-4;
  for (std::size_t k = 0; k < s.waypoints.size(); ++k) {
    const double judged = judge.results()[k].time;
    EXPECT_GE(ref.arrival(k), judged - 1e-4) << "waypoint " << k;
    EXPECT_LE(ref.arrival(k), judged + kArrivalTol) << "waypoint " << k;
  }
  // From waypoint 2 on: the earlier ones are not searched for, the later ones are the same.
  ref.FindArrivals(s.waypoints, 2);
  EXPECT_TRUE(std::isnan(ref.arrival(0)));
  EXPECT_TRUE(std::isnan(ref.arrival(1)));
  EXPECT_NEAR(ref.arrival(4), judge.results()[4].time, kArrivalTol);
  EXPECT_TRUE(std::isnan(ref.arrival(5))) << "beyond the route";
}

// A plan made with the sway is followed on the swaying model: the samples are the path of an
// independent integration with the cilia at φ + φ̄(t), their heading is that body axis, and
// their turn rate its rate (against central differences of the headings).
TEST(ReferencePath, OnTheSwayingModelFollowsTheBodyAxis) {
  Scenario s = TrackingScenario(Example("turn90"));
  s.planned_sway = model::SwayParameters{};
  s.planned_sway->phase = 1.0;
  const auto planned = optimal_control::CollocationSolver().Solve(s);
  ASSERT_TRUE(planned.verification.passed) << planned.summary.message;
  const model::FieldSchedule& plan = planned.schedule;
  const model::SwayPath sway = model::PlannedSwayPath(s, 0.0, 0.0);
  ReferencePath ref;
  ref.Build(s.cell, s.start, plan, 2e-3, 1.0, {}, &sway);
  const model::OverdampedDynamics dyn(s.cell);
  model::OverdampedDynamics::State x(s.start.x, s.start.y, s.start.heading);
  const double h = 1e-6;
  std::size_t hint = 0;
  double t = 0.0;
  for (; t < plan.Duration() - 0.5 * h; t += h)
    x += h * dyn.Rates(x[2] + sway.SpiralAngle(t), plan.FieldAt(t, &hint));
  const auto& end = ref.samples()[ref.plan_samples() - 1];
  constexpr double kPositionTol = 0.05e-6;  // as above: both integrations ≪ 0.05 µm off
  EXPECT_NEAR(end.x, x[0], kPositionTol);
  EXPECT_NEAR(end.y, x[1], kPositionTol);
  EXPECT_NEAR(end.heading, x[2] + sway.SpiralAngle(end.time), 1e-6);
  // ḃ by central differences over 2 ms: the field's rows make b'' jump, so the difference is
  // off by up to ~h·|Δb''| (≲ 0.02 rad/s); the sway alone adds up to 4 rad/s.
  constexpr double kRateTol = 0.05;
  const auto& r = ref.samples();
  double largest_sway = 0.0;
  for (std::size_t i = 1; i + 1 < ref.plan_samples(); ++i) {
    const double central = (r[i + 1].heading - r[i - 1].heading) / (r[i + 1].time - r[i - 1].time);
    EXPECT_NEAR(r[i].turn_rate, central, kRateTol) << "sample " << i;
    EXPECT_NEAR(r[i].sway_rate, sway.SpiralRate(r[i].time), 1e-12);
    largest_sway = std::max(largest_sway, std::abs(r[i].sway_rate));
  }
  EXPECT_GT(largest_sway, 1.0) << "the plan should span a good part of the sway";
}

TEST(TrackingScenario, TakesTheReserveOutAndRejectsABadOne) {
  const Scenario s = Example("obstacle");
  const Scenario t = TrackingScenario(s);
  EXPECT_DOUBLE_EQ(t.waypoints[0].radius, 0.5 * s.waypoints[0].radius);
  EXPECT_DOUBLE_EQ(t.obstacles[0].radius, s.obstacles[0].radius + 25e-6);
  EXPECT_DOUBLE_EQ(t.cell.delta, s.cell.delta / 0.75);
  EXPECT_DOUBLE_EQ(*t.field.max_rate, 0.7 * *s.field.max_rate);
  EXPECT_DOUBLE_EQ(t.field.min_magnitude, 0.6 * s.field.max_magnitude);
  EXPECT_DOUBLE_EQ(t.turn_rate_fraction, 1.0);  // no turn-rate reserve by default
  // A turn-rate reserve bounds the planned turn rate and keeps the cell's drag.
  TrackingReserve rate;
  rate.turn_reserve = 0.0;
  rate.turn_rate_reserve = 0.1;
  const Scenario b = TrackingScenario(s, rate);
  EXPECT_DOUBLE_EQ(b.turn_rate_fraction, 0.9);
  EXPECT_DOUBLE_EQ(b.cell.delta, s.cell.delta);
  for (const auto& [name, value] :
       {std::pair{"turn_reserve", -0.1}, std::pair{"turn_rate_reserve", 0.95},
        std::pair{"turn_rate_reserve", std::nan("")}}) {
    TrackingReserve bad;
    (std::string(name) == "turn_reserve" ? bad.turn_reserve : bad.turn_rate_reserve) = value;
    try {
      (void)TrackingScenario(s, bad);
      FAIL() << "no exception for " << name << " = " << value;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
  }
}

// The ladder a planner walks down when the full reserve finds no plan: the full one, half of it,
// none (the last is the scenario itself: TrackingScenario changes nothing).
TEST(TrackingScenario, RelaxedReservesHalveThenDropTheReserve) {
  TrackingReserve full;
  full.clearance = 40e-6;
  full.turn_reserve = 0.3;
  full.turn_rate_reserve = 0.2;
  const std::array<TrackingReserve, 3> r = RelaxedReserves(full);
  EXPECT_DOUBLE_EQ(r[0].clearance, 40e-6);
  EXPECT_DOUBLE_EQ(r[0].turn_reserve, 0.3);
  EXPECT_DOUBLE_EQ(r[1].waypoint_fraction, 0.75);
  EXPECT_DOUBLE_EQ(r[1].clearance, 20e-6);
  EXPECT_DOUBLE_EQ(r[1].turn_reserve, 0.15);
  EXPECT_DOUBLE_EQ(r[1].rate_reserve, 0.5 * full.rate_reserve);
  EXPECT_DOUBLE_EQ(r[1].min_field_fraction, 0.5 * full.min_field_fraction);
  EXPECT_DOUBLE_EQ(r[1].turn_rate_reserve, 0.1);
  EXPECT_DOUBLE_EQ(r[2].turn_rate_reserve, 0.0);
  const Scenario s = Example("obstacle");
  const Scenario none = TrackingScenario(s, r[2]);
  EXPECT_DOUBLE_EQ(none.waypoints[0].radius, s.waypoints[0].radius);
  EXPECT_DOUBLE_EQ(none.obstacles[0].radius, s.obstacles[0].radius);
  EXPECT_DOUBLE_EQ(none.cell.delta, s.cell.delta);
  EXPECT_DOUBLE_EQ(*none.field.max_rate, *s.field.max_rate);
  EXPECT_DOUBLE_EQ(none.field.min_magnitude, s.field.min_magnitude);
  EXPECT_DOUBLE_EQ(none.turn_rate_fraction, s.turn_rate_fraction);
  for (const TrackingReserve& each : r)
    EXPECT_NO_THROW(each.Validate());
}

// The ladder walked: a planner that plans only the half reserve's scenario (its waypoint discs at
// 0.75 of the scenario's) is asked for the full one, then the half, and the half is returned;
// one that never plans leaves no schedule and its last message; one that plans at once is not
// relaxed.
TEST(TrackingScenario, PlanWithRelaxedReservesWalksTheLadderToTheFirstThatPlans) {
  const Scenario s = Example("obstacle");
  const TrackingReserve full = ReplanningReserve();
  const double radius = s.waypoints[0].radius;
  int calls = 0;
  const RelaxedPlan half = PlanWithRelaxedReserves(
      s, full, [&](const Scenario& t, std::string& message) -> std::optional<model::FieldSchedule> {
        ++calls;
        if (t.waypoints[0].radius != 0.75 * radius) {
          message = "no plan " + std::to_string(calls);
          return std::nullopt;
        }
        return model::FieldSchedule::Constant(FieldVector(100.0, 0.0));
      });
  EXPECT_EQ(calls, 2);
  ASSERT_TRUE(half.schedule.has_value());
  EXPECT_TRUE(half.relaxed);
  EXPECT_DOUBLE_EQ(half.reserve.waypoint_fraction, 0.75);
  EXPECT_DOUBLE_EQ(half.reserve.turn_reserve, 0.5 * full.turn_reserve);
  calls = 0;
  const RelaxedPlan none =
      PlanWithRelaxedReserves(s, full, [&](const Scenario&, std::string& message) {
        message = "no plan " + std::to_string(++calls);
        return std::optional<model::FieldSchedule>();
      });
  EXPECT_EQ(calls, 3);
  EXPECT_FALSE(none.schedule.has_value());
  EXPECT_TRUE(none.relaxed);
  EXPECT_EQ(none.message, "no plan 3");
  const RelaxedPlan first = PlanWithRelaxedReserves(s, full, [](const Scenario&, std::string&) {
    return std::optional<model::FieldSchedule>(
        model::FieldSchedule::Constant(FieldVector(100.0, 0.0)));
  });
  ASSERT_TRUE(first.schedule.has_value());
  EXPECT_FALSE(first.relaxed);
  EXPECT_DOUBLE_EQ(first.reserve.turn_reserve, full.turn_reserve);
}

// Without sway the tracker reaches the waypoints of three examples on most cells (measured 94-98 %
// on 100 cells each, docs/control.md): at p = 0.94 fewer than 30 of 40 cells has probability
// < 1e-3, so 75 % over 40 seeded cells fails only when the controller breaks.
TEST(TrackingController, ReachesTheWaypointsOfThreeExamplesWithoutSway) {
  for (const char* name : {"turn90", "uturn", "narrow_chamber"}) {
    const Scenario s = Example(name, "plant: {sway: none}\n");
    ClosedLoopOptions o;
    o.cells = 40;
    o.seed = 3;
    const ClosedLoopSummary r = RunClosedLoop(s, Tracking(s, TrackingPlan(s)), o);
    EXPECT_GE(r.success_fraction, 0.75) << name << ": " << r.BriefReport();
    // The limits held by construction: the electrodes never clipped a command.
    EXPECT_EQ(r.clipped_ticks, 0) << name;
  }
}

// Under the reference condition (sway, mismatch, camera) the tracker beats the 2005 rig's
// pointing on the U-turn (measured 85 % against 42 %, docs/control.md).
TEST(TrackingController, BeatsPointingUnderTheReferenceCondition) {
  const Scenario s = Example("uturn");
  ClosedLoopOptions o;
  o.cells = 60;
  o.seed = 5;
  const ClosedLoopSummary tracked = RunClosedLoop(s, Tracking(s, TrackingPlan(s)), o);
  const ClosedLoopSummary pointed = RunClosedLoop(
      s, [] { return std::make_unique<PointAtWaypointController>(); }, o);
  EXPECT_GE(tracked.success_fraction, 0.6) << tracked.BriefReport();
  EXPECT_GT(tracked.success_fraction, pointed.success_fraction + 0.15)
      << tracked.BriefReport() << " / " << pointed.BriefReport();
  EXPECT_EQ(tracked.clipped_ticks, 0);
}

TEST(TrackingController, UpdateNeitherAllocatesNorThrows) {
  const Scenario s = Example("turn90");
  TrackingController::Options to;
  to.plan_cell = TrackingScenario(s).cell;
  TrackingController tc(TrackingPlan(s), to);
  tc.Reset(ContextFor(s));
  model::Plant plant(s, 5.0);
  plant.Reset(model::DrawPlantCell(s, 1, 0), s.start_field);
  const long before = testing::AllocationCount();
  for (int k = 0; k < 3000 && plant.status() == model::Plant::Status::kRunning; ++k) {
    static_assert(noexcept(tc.Update(kProbe)));
    plant.Step(tc.Update(PlantMeasurement(plant)));
  }
  EXPECT_EQ(testing::AllocationCount(), before);
}

// The controller's own judge passes a waypoint only with the estimate's error in hand. A cell
// of the nominal model swims straight along its axis, at angle γ, through a point d to the side
// of a 40 µm disc 600 µm ahead, under a constant field along its axis (the plan, from a start
// at that offset), seen noise-free every 10 ms, 10 ms late; the controller is told the camera's
// σ is 4 µm and 0.05 rad. With 3 σ the judge's disc is 40 − 12 = 28 µm: d = 34 µm (inside the
// true disc, outside the judged one) is not passed and d = 20 µm is; without the margin
// d = 34 µm is passed. A heading window of 20° around the disc's +X is likewise 20° − 8.6° =
// 11.4° for the judge: γ = 15° through the centre is not passed with 3 σ, γ = 8° is, and γ = 15°
// is without the margin. The frames follow the model the estimator predicts with, so its
// estimate is the track and only the margin decides.
TEST(TrackingController, ItsJudgePassesAWaypointOnlyWithTheEstimatesErrorInHand) {
  const auto passed = [&](double offset, double gamma_deg, bool window, double sigmas) {
    const double gamma = gamma_deg * kPi / 180.0;
    const Eigen::Vector2d axis(std::cos(gamma), std::sin(gamma));
    const Eigen::Vector2d side(-axis.y(), axis.x());
    const Eigen::Vector2d centre(600e-6, 0.0);
    const Eigen::Vector2d start = centre - 600e-6 * axis + offset * side;
    const FieldVector field = 500.0 * axis;
    const model::FieldSchedule plan = model::FieldSchedule::Constant(field);
    const Scenario s = model::ParseScenario(
        "start: {x_um: " + std::to_string(start.x() * 1e6) + ", y_um: " +
            std::to_string(start.y() * 1e6) + ", heading_deg: " + std::to_string(gamma_deg) +
            "}\n"
            "field: {max_V_per_cm: 5.0, min_V_per_cm: 0.5}\n"
            "waypoints: [{x_um: 600, y_um: 0, radius_um: 40" +
            (window ? std::string(", heading_deg: 0, heading_tol_deg: 20") : std::string()) +
            "}]\n",
        "judge");
    const double speed = model::OverdampedDynamics(s.cell).Rates(gamma, field)[0] / axis.x();
    ControlContext context;
    context.scenario = &s;
    context.position_noise = 4e-6;
    context.angle_noise = 0.05;
    TrackingController::Options o;
    o.judge_margin_sigmas = sigmas;
    TrackingController tc(plan, o);
    tc.Reset(context);
    for (int k = 0; k <= 1500; ++k) {
      Measurement m;
      m.time = 1e-3 * k;
      m.valid = k >= 10;
      m.frame_time = std::floor((m.time - 0.01) / 0.01 + 1e-9) * 0.01;
      m.position = start + speed * m.frame_time * axis;
      m.body_angle = gamma;
      tc.Update(m);
    }
    return tc.next_waypoint() == 1;
  };
  EXPECT_FALSE(passed(34e-6, 0.0, false, 3.0)) << "34 um: outside the judged 28 um disc";
  EXPECT_TRUE(passed(20e-6, 0.0, false, 3.0)) << "20 um: inside it";
  EXPECT_TRUE(passed(34e-6, 0.0, false, 0.0)) << "without the margin the true 40 um disc";
  EXPECT_FALSE(passed(0.0, 15.0, true, 3.0)) << "15 deg: outside the judged 11.4 deg window";
  EXPECT_TRUE(passed(0.0, 8.0, true, 3.0)) << "8 deg: inside it";
  EXPECT_TRUE(passed(0.0, 15.0, true, 0.0)) << "without the margin the true 20 deg window";
  // The defaults: no margin for the tracker alone, 3 σ for the re-planner's tracker.
  EXPECT_EQ(TrackingController::Options{}.judge_margin_sigmas, 0.0);
  EXPECT_EQ(ReplanningTrackerOptions().judge_margin_sigmas, 3.0);
}

// The blind start's rule: a wall nearer the start than the cell swims at E_max while the rate
// limit turns the field round (2 E_max / max_rate = 2 · 5 / 25 = 0.4 s here) keeps the field off
// until the first frame. The threshold is checked on both sides of v · 0.4 s, for a chamber wall
// and for an obstacle's rim, and the rule is off without a rate limit.
TEST(TrackingController, KeepsTheFieldOffUntilTheFirstFrameOnlyNearAWall) {
  const auto scenario = [](double wall_um, double obstacle_um, const std::string& rate) {
    return model::ParseScenario(
        "start: {x_um: 0, y_um: 0, heading_deg: 0}\n"
        "field: {max_V_per_cm: 5.0, min_V_per_cm: 0.5, max_rate_V_per_cm_per_s: " +
            rate +
            "}\n"
            "chamber: {x_min_um: -3000, x_max_um: 3000, y_min_um: " +
            std::to_string(-wall_um) +
            ", y_max_um: 3000}\n"
            "obstacles: [{x_um: 0, y_um: " +
            std::to_string(obstacle_um + 100.0) +
            ", radius_um: 100}]\n"
            "waypoints: [{x_um: 1000, y_um: 0}]\n",
        "blind");
  };
  const Scenario far = scenario(2000, 2000, "25");
  const double reach_um =
      1e6 * model::OverdampedDynamics(far.cell).Rates(0.0, FieldVector(500, 0)).head<2>().norm() *
      0.4;
  ASSERT_GT(reach_um, 100.0);
  ASSERT_LT(reach_um, 1500.0);
  EXPECT_FALSE(StartNearerThanTurnRound(far));
  EXPECT_TRUE(StartNearerThanTurnRound(scenario(0.98 * reach_um, 2000, "25")));
  EXPECT_FALSE(StartNearerThanTurnRound(scenario(1.02 * reach_um, 2000, "25")));
  EXPECT_TRUE(StartNearerThanTurnRound(scenario(2000, 0.98 * reach_um, "25")));
  EXPECT_FALSE(StartNearerThanTurnRound(scenario(2000, 1.02 * reach_um, "25")));
  EXPECT_FALSE(StartNearerThanTurnRound(scenario(0.5 * reach_um, 2000, "unlimited")));
  // The examples: only the 300 µm channel starts within reach of a wall.
  EXPECT_TRUE(StartNearerThanTurnRound(Example("narrow_chamber")));
  for (const char* name : {"straight", "turn90", "obstacle", "wall"})
    EXPECT_FALSE(StartNearerThanTurnRound(Example(name))) << name;
  // In the channel the tracker's default keeps the field off until the first frame (10 ms).
  const Scenario channel = Example("narrow_chamber");
  TrackingController::Options o;
  o.plan_cell = TrackingScenario(channel).cell;
  TrackingController tc(TrackingPlan(channel), o);
  tc.Reset(ContextFor(channel));
  model::Plant plant(channel, 1.0);
  plant.Reset(model::DrawPlantCell(channel, 1, 0));
  int off_ticks = 0;
  for (int k = 0; k < 30; ++k) {
    const FieldVector e = tc.Update(PlantMeasurement(plant));
    off_ticks += e.isZero() ? 1 : 0;
    plant.Step(e);
  }
  EXPECT_EQ(off_ticks, 10);
}

// The ideal plant (no sway, noise, mismatch or start error, a perfect camera) with these
// waypoints in an 8 × 6 mm chamber, and a plan straight along x at 5 V/cm for `duration`.
struct StraightPlanOnTheIdealPlant {
  Scenario scenario;
  model::FieldSchedule plan;
  StraightPlanOnTheIdealPlant(const std::string& waypoints, double duration)
      : scenario(model::ParseScenario(
            "start: {x_um: 0, y_um: 0, heading_deg: 0}\n"
            "field: {max_V_per_cm: 5.0, min_V_per_cm: 0.5, max_rate_V_per_cm_per_s: 25}\n"
            "chamber: {x_min_um: -3000, x_max_um: 5000, y_min_um: -3000, y_max_um: 3000}\n"
            "waypoints: " +
                waypoints +
                "\n"
                "plant: {sway: none, noise_magnitude: 0, mismatch_fraction: 0, start_error_um: 0,\n"
                "        start_error_deg: 0, position_noise_um: 0, angle_noise_deg: 0}\n",
            "straight plan")),
        plan(std::vector<model::FieldSchedule::Row>{{0.0, FieldVector(500, 0)},
                                                    {duration, FieldVector(500, 0)}}) {}

  // The tracker on the plant from `start` (the scenario's when empty) until the run is decided:
  // the plant's status; `returned` gets whether the tracker was returning while its judge's
  // next waypoint was `returning_to`; allocations in Update (the returning ticks included) are
  // expected to be 0.
  model::Plant::Status Run(bool return_to_missed, std::optional<model::Pose> start,
                           std::size_t returning_to, bool* returned) const {
    TrackingController::Options o;
    o.return_to_missed = return_to_missed;
    TrackingController tc(plan, o);
    tc.Reset(ContextFor(scenario));
    model::PlantCell cell = model::DrawPlantCell(scenario, 1, 0);
    if (start) cell.start = *start;
    model::Plant plant(scenario, 12.0);
    plant.Reset(cell);
    *returned = false;
    long allocations = 0;
    for (int k = 0; k < 12000 && plant.status() == model::Plant::Status::kRunning; ++k) {
      const Measurement m = PlantMeasurement(plant);
      const long before = testing::AllocationCount();
      const FieldVector e = tc.Update(m);
      allocations += testing::AllocationCount() - before;
      *returned = *returned || (tc.returning() && tc.next_waypoint() == returning_to);
      plant.Step(e);
    }
    EXPECT_EQ(allocations, 0);
    return plant.status();
  }
};

// A cell that starts 400 µm to the side of a straight plan passes its waypoint by: the tracker
// closes the cross-track error at most at its approach angle. With the return to a missed
// waypoint it turns back into the disc; without it the waypoint is never reached. It is on by
// default.
TEST(TrackingController, ReturnsToAWaypointTheCellPassedBy) {
  const StraightPlanOnTheIdealPlant p("[{x_um: 500, y_um: 0, radius_um: 40}]", 1.5);
  const model::Pose beside{0.0, 400e-6, 0.0};
  EXPECT_TRUE(TrackingController::Options{}.return_to_missed);
  bool returned = false;
  EXPECT_EQ(p.Run(true, beside, 0, &returned), model::Plant::Status::kSucceeded);
  EXPECT_TRUE(returned);
  EXPECT_NE(p.Run(false, beside, 0, &returned), model::Plant::Status::kSucceeded);
  EXPECT_FALSE(returned);
  // The factory by name passes it to the tracker, alone or in the re-planner.
  const model::FieldSchedule& plan = p.plan;
  for (const bool on : {false, true}) {
    ControllerSettings settings;
    settings.return_to_missed = on;
    auto tracking = MakeControllerFactory("tracking", p.scenario, &plan, settings)();
    EXPECT_EQ(dynamic_cast<TrackingController&>(*tracking).options().return_to_missed, on);
    auto receding = MakeControllerFactory("receding-horizon", p.scenario, &plan, settings)();
    EXPECT_EQ(
        dynamic_cast<RecedingHorizonController&>(*receding).tracker().options().return_to_missed,
        on);
  }
}

// A plan that does not reach the next waypoint (a re-plan's window that ended before it, the
// re-plans after it failing) is not followed off along its extension: miss_time past its end
// the tracker steers to the waypoint, and the plant judges it reached. The plan runs straight
// through the first waypoint; the second is 700 µm to the side.
TEST(TrackingController, SteersToTheNextWaypointWhenThePlanRunsOutBeforeIt) {
  const StraightPlanOnTheIdealPlant p(
      "[{x_um: 500, y_um: 0, radius_um: 40}, {x_um: 900, y_um: 700, radius_um: 40}]", 1.0);
  bool returned = false;
  EXPECT_EQ(p.Run(true, std::nullopt, 1, &returned), model::Plant::Status::kSucceeded);
  EXPECT_TRUE(returned);
  EXPECT_NE(p.Run(false, std::nullopt, 1, &returned), model::Plant::Status::kSucceeded);
  EXPECT_FALSE(returned);
}

TEST(TrackingController, RejectsInvalidOptionsNamingThem) {
  const auto expect_named = [](const TrackingController::Options& o, const std::string& name) {
    try {
      TrackingController tc(model::FieldSchedule::Constant(FieldVector(500, 0)), o);
      ADD_FAILURE() << "no exception for " << name;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
  };
  TrackingController::Options o;
  o.max_approach_angle = 2.0;
  expect_named(o, "max_approach_angle");
  o = {};
  o.route_chord_length = 0.0;
  expect_named(o, "route_chord_length");
  o = {};
  o.judge_margin_sigmas = std::numeric_limits<double>::quiet_NaN();
  expect_named(o, "judge_margin_sigmas");
  o = {};
  o.miss_time = 0.0;
  expect_named(o, "miss_time");
  o = {};
  o.estimator.torque_scale_sigma = kNaN;
  expect_named(o, "torque_scale_sigma");
  o = {};
  o.estimator.speed_scale_sigma = 1.5;
  expect_named(o, "speed_scale_sigma");
  RecedingHorizonController::Options r;
  r.torque_margin = -1.0;
  try {
    r.Validate();
    ADD_FAILURE() << "no exception for torque_margin";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("torque_margin"), std::string::npos) << e.what();
  }
  r = {};
  r.obstacle_torque_margin = kNaN;
  try {
    r.Validate();
    ADD_FAILURE() << "no exception for obstacle_torque_margin";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("obstacle_torque_margin"), std::string::npos) << e.what();
  }
}

// An obstacle is in the way of a segment that passes inside its radius, not of one that passes
// outside it, ends short of it, or starts past it; the wall example's discs block the straight
// way from its start to its goal, and a scenario without obstacles never has one in the way.
TEST(ObstacleInTheWay, IsASegmentThatPassesInsideAnObstaclesRadius) {
  const Scenario s = Example("obstacle");  // a 250 µm disc at (1000, 0) µm
  const Eigen::Vector2d start(0.0, 0.0), goal(2000e-6, 0.0);
  EXPECT_TRUE(ObstacleInTheWay(s, start, goal));
  EXPECT_TRUE(ObstacleInTheWay(s, Eigen::Vector2d(0.0, 240e-6), Eigen::Vector2d(2000e-6, 240e-6)));
  EXPECT_FALSE(ObstacleInTheWay(s, Eigen::Vector2d(0.0, 260e-6), Eigen::Vector2d(2000e-6, 260e-6)));
  EXPECT_FALSE(ObstacleInTheWay(s, start, Eigen::Vector2d(700e-6, 0.0)));
  EXPECT_FALSE(ObstacleInTheWay(s, Eigen::Vector2d(1300e-6, 0.0), goal));
  EXPECT_TRUE(ObstacleInTheWay(Example("wall"), start, goal));
  EXPECT_FALSE(ObstacleInTheWay(Example("straight"), start, goal));
}

// A re-plan's cell turns as a cell m σ_τ weaker than the estimate would, and swims at k_v: the
// estimate (k_v 1.1, k_τ 0.9, σ_τ 0.1) at margin 2 is the cell of k_τ 0.7; at 0 the estimate's.
TEST(ReplanningCell, LowersTheTorqueScaleByTheMarginsStandardDeviations) {
  const model::CellParameters nominal = model::CellParameters::TableOne();
  StateEstimate e;
  e.speed_scale = 1.1;
  e.torque_scale = 0.9;
  e.torque_scale_sigma = 0.1;
  const model::OverdampedDynamics base(nominal);
  const model::OverdampedDynamics cautious(ReplanningCell(nominal, e, 2.0));
  const model::OverdampedDynamics estimated(ReplanningCell(nominal, e, 0.0));
  constexpr double kRoundoff = 1e-12;  // products of the same closed forms
  const FieldVector field(-120.0, 260.0);
  const auto a = base.Rates(0.3, field), b = cautious.Rates(0.3, field),
             c = estimated.Rates(0.3, field);
  EXPECT_NEAR(b[2], 0.7 * a[2], kRoundoff * std::abs(a[2]));
  EXPECT_NEAR(c[2], 0.9 * a[2], kRoundoff * std::abs(a[2]));
  EXPECT_NEAR(b.head<2>().norm(), 1.1 * a.head<2>().norm(), kRoundoff * a.head<2>().norm());
}

ControllerFactory Receding(const Scenario& s, const model::FieldSchedule& plan,
                           const RecedingHorizonController::Options& o) {
  return [&s, plan, o] { return std::make_unique<RecedingHorizonController>(s, plan, o); };
}

// Re-plans are installed, every splice keeps the rate limit (the electrodes clip nothing, and
// the command's change on every tick is within max_rate·Δ), and the run is the same on 1 and 2
// threads.
TEST(RecedingHorizonController, SplicesWithinTheRateLimitAndIsDeterministic) {
  const Scenario s = Example("turn90");
  const model::FieldSchedule plan = ReplanningPlan(s);
  RecedingHorizonController::Options o;
  RecedingHorizonController rhc(s, plan, o);
  rhc.Reset(ContextFor(s));
  model::Plant plant(s, 8.0);
  plant.Reset(model::DrawPlantCell(s, 2, 0), s.start_field);
  const double step = *s.field.max_rate / s.plant.actuator_rate;
  std::optional<FieldVector> last;
  double worst = 0.0;
  for (int k = 0; k < 6000 && plant.status() == model::Plant::Status::kRunning; ++k) {
    const FieldVector e = rhc.Update(PlantMeasurement(plant));
    rhc.BackgroundWork();
    if (last) worst = std::max(worst, (e - *last).norm());
    last = e;
    plant.Step(e);
  }
  const auto c = rhc.counters();
  EXPECT_GT(c.requested, 3);
  EXPECT_GT(c.installed, 0) << "failed " << c.failed << ", stale " << c.stale;
  EXPECT_LE(worst, step * (1.0 + 1e-9));
  EXPECT_EQ(plant.clipped_ticks(), 0);

  ClosedLoopOptions run;
  run.cells = 4;
  run.seed = 11;
  std::vector<CellRecord> one, two;
  run.threads = 1;
  run.on_cell = [&](const CellRecord& r) { one.push_back(r); };
  const ClosedLoopSummary a = RunClosedLoop(s, Receding(s, plan, o), run);
  run.threads = 2;
  run.on_cell = [&](const CellRecord& r) { two.push_back(r); };
  const ClosedLoopSummary b = RunClosedLoop(s, Receding(s, plan, o), run);
  ASSERT_EQ(one.size(), two.size());
  for (std::size_t i = 0; i < one.size(); ++i) {
    EXPECT_EQ(one[i].outcome, two[i].outcome);
    EXPECT_EQ(one[i].time, two[i].time);
    EXPECT_EQ(one[i].ticks, two[i].ticks);
  }
  EXPECT_EQ(a.succeeded, b.succeeded);
  EXPECT_EQ(a.clipped_ticks, 0);
}

// Under the reference condition the re-planner reaches every waypoint on most cells of three
// examples (measured 100, 98, 88 % on 100 cells, docs/control.md): at p = 0.88, 13 or fewer of
// 20 cells has probability 0.007, so 70 % over 20 seeded cells fails only when it breaks. Once
// the phase is estimated its plans are made with the sway (their samples carry φ̄').
TEST(RecedingHorizonController, ReachesTheWaypointsOfThreeExamplesUnderTheReferenceCondition) {
  for (const char* name : {"straight", "turn90", "wall"}) {
    const Scenario s = Example(name);
    const model::FieldSchedule plan = ReplanningPlan(s);
    ClosedLoopOptions run;
    run.cells = 20;
    run.seed = 7;
    const ClosedLoopSummary r = RunClosedLoop(s, Receding(s, plan, {}), run);
    EXPECT_GE(r.success_fraction, 0.7) << name << ": " << r.BriefReport();
    EXPECT_EQ(r.clipped_ticks, 0) << name;
  }
  // One cell by hand: the plan it follows at the end was made with the sway.
  const Scenario s = Example("straight");
  RecedingHorizonController rhc(s, ReplanningPlan(s), {});
  rhc.Reset(ContextFor(s));
  model::Plant plant(s, 5.0);
  plant.Reset(model::DrawPlantCell(s, 7, 0), s.start_field);
  for (int k = 0; k < 600 && plant.status() == model::Plant::Status::kRunning; ++k) {
    plant.Step(rhc.Update(PlantMeasurement(plant)));
    rhc.BackgroundWork();
  }
  ASSERT_GT(rhc.counters().installed, 0);
  double largest_sway = 0.0;
  for (const ReferencePath::Sample& r : rhc.tracker().reference().samples())
    largest_sway = std::max(largest_sway, std::abs(r.sway_rate));
  EXPECT_GT(largest_sway, 0.5);
}

// Cell 0 of seed `seed` under `rhc` for up to `ticks` ticks (or until it is judged); the
// controller's counters.
RecedingHorizonController::Counters RunTicks(const Scenario& s, RecedingHorizonController& rhc,
                                             int seed, int ticks) {
  rhc.Reset(ContextFor(s));
  model::Plant plant(s, ticks * 1e-3 + 1.0);
  plant.Reset(model::DrawPlantCell(s, seed, 0), s.start_field);
  for (int k = 0; k < ticks && plant.status() == model::Plant::Status::kRunning; ++k) {
    const FieldVector e = rhc.Update(PlantMeasurement(plant));
    rhc.BackgroundWork();
    plant.Step(e);
  }
  return rhc.counters();
}

// Every failed re-plan that stopped at the iteration cap is counted as such, and every solve
// that found no warm start (neither the previous solution nor the first plan reaches the
// window's first waypoint when re-simulated from the request) as cold. A first "plan" that
// swims the other way never reaches it, and a budget of one iteration converges nothing, so
// there is never a previous solution: every solve is cold and stops at the cap.
TEST(RecedingHorizonController, CountsColdStartsAndReplansStoppedAtTheIterationCap) {
  const Scenario s = Example("straight");
  const FieldVector away(-3e2, 0.0);  // 3 V/cm toward −X: the cell turns round and swims off
  const model::FieldSchedule plan({{0.0, away}, {1.0, away}});
  RecedingHorizonController::Options o;
  o.max_iterations = 1;
  RecedingHorizonController rhc(s, plan, o);
  const auto c = RunTicks(s, rhc, 3, 800);
  ASSERT_GT(c.requested, 2);
  EXPECT_EQ(c.installed, 0);
  EXPECT_EQ(c.failed, c.requested);  // each request solved in the BackgroundWork after it
  EXPECT_EQ(c.iteration_limit, c.failed);
  EXPECT_EQ(c.cold_started, c.failed);
  EXPECT_EQ(c.infeasible + c.unverified, 0);  // every failure is the cap's

  // The same cell from the real first plan with the default budget: solves converge and are
  // installed; the failures at the cap are among the failures, and every request is accounted
  // for once (or still pending).
  RecedingHorizonController good(s, ReplanningPlan(s), RecedingHorizonController::Options{});
  const auto g = RunTicks(s, good, 3, 800);
  EXPECT_GT(g.installed, 0);
  EXPECT_LE(g.iteration_limit + g.infeasible + g.unverified, g.failed);
  EXPECT_LE(g.cold_started, g.requested);
  EXPECT_LE(g.requested - (g.installed + g.failed + g.stale + g.worse), 1);
  EXPECT_EQ(g.deadline, 0);  // deterministic mode has no wall-clock deadline

  // Every solve's wall time is kept: as many as the requests solved, each > 0.
  std::vector<long> histogram;
  good.AddSolveTimes(histogram);
  long solves = 0;
  for (const long n : histogram)
    solves += n;
  EXPECT_GE(solves, g.installed + g.failed + g.stale + g.worse);
  EXPECT_LE(solves, g.requested);
  EXPECT_GT(SolveTimeQuantile(histogram, 0.5), 0.0);
  EXPECT_LE(SolveTimeQuantile(histogram, 0.5), SolveTimeQuantile(histogram, 0.99));
}

// Over a closed-loop run the re-planner's counters add up across cells: every request is
// installed, failed, refused, or still pending when its cell ended; every solve is timed; and
// the counts are the same on one and two threads.
TEST(RecedingHorizonController, TalliesItsRequestsOverTheCellsOfARun) {
  const Scenario s = Example("turn90");
  const model::FieldSchedule plan = ReplanningPlan(s);
  ControllerTally tallies[2];
  for (int threads : {1, 2}) {
    ClosedLoopOptions run;
    run.cells = 3;
    run.seed = 4;
    run.threads = threads;
    const ControllerTally t = RunClosedLoop(s, Receding(s, plan, {}), run).tally;
    const long settled =
        t.Count("installed") + t.Count("failed") + t.Count("stale") + t.Count("worse");
    EXPECT_GT(t.Count("installed"), 0);
    EXPECT_LE(settled, t.Count("requested"));
    EXPECT_LE(t.Count("requested"), settled + run.cells);
    EXPECT_LE(t.Count("iteration_limit") + t.Count("deadline") + t.Count("infeasible") +
                  t.Count("unverified"),
              t.Count("failed"));
    EXPECT_GE(t.Solves(), settled);
    EXPECT_LE(t.Solves(), t.Count("requested"));
    tallies[threads - 1] = t;
  }
  EXPECT_EQ(tallies[0].counts, tallies[1].counts);
}

// The quantiles of a solve-time histogram: the midpoint of the bin that holds the quantile.
TEST(SolveTimeQuantile, ReadsTheBinThatHoldsTheQuantile) {
  constexpr double kBin = RecedingHorizonController::kSolveTimeBin;
  constexpr double kExact = 1e-15;  // midpoints of bins, products of small integers and kBin
  std::vector<long> h(RecedingHorizonController::kSolveTimeBins, 0);
  EXPECT_EQ(SolveTimeQuantile(h, 0.5), 0.0);                     // no solve
  h[3] = 10;                                                     // ten solves in [1.5, 2) ms
  h[10] = 10;                                                    // ten in [5, 5.5) ms
  EXPECT_NEAR(SolveTimeQuantile(h, 0.5), 3.5 * kBin, kExact);    // the 10th of 20
  EXPECT_NEAR(SolveTimeQuantile(h, 0.55), 10.5 * kBin, kExact);  // the 11th
  EXPECT_NEAR(SolveTimeQuantile(h, 0.99), 10.5 * kBin, kExact);
  EXPECT_NEAR(SolveTimeQuantile(h, 0.0), 3.5 * kBin, kExact);  // the first solve
}

// A wall-clock deadline no solve can meet: in threaded mode every solve stops at it, is counted
// as failed and as stopped at the deadline, and nothing is installed.
TEST(RecedingHorizonController, CountsSolvesStoppedAtTheDeadline) {
  const Scenario s = Example("turn90");
  RecedingHorizonController::Options o;
  o.threaded = true;
  o.deadline = 1e-6;
  RecedingHorizonController rhc(s, ReplanningPlan(s), o);
  rhc.Reset(ContextFor(s));
  model::Plant plant(s, 3.0);
  plant.Reset(model::DrawPlantCell(s, 2, 0), s.start_field);
  for (int k = 0; k < 600 && plant.status() == model::Plant::Status::kRunning; ++k) {
    plant.Step(rhc.Update(PlantMeasurement(plant)));
    if (k % 100 == 0) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  const auto c = rhc.counters();
  ASSERT_GT(c.failed, 0);
  EXPECT_EQ(c.deadline, c.failed);
  EXPECT_EQ(c.installed, 0);
}

// Re-plans whose first leg passes the obstacle example's disc are solved round both sides
// (ReplanningOptions), and on some of these cells a plan round the other side than its guess is
// installed; with try_other_side off, none is.
TEST(RecedingHorizonController, InstallsPlansRoundTheOtherSideOfAnObstacle) {
  const Scenario s = Example("obstacle");
  const model::FieldSchedule plan = ReplanningPlan(s);
  ASSERT_TRUE(RecedingHorizonController::Options{}.replanning.try_other_side);
  RecedingHorizonController::Options off;
  off.replanning.try_other_side = false;
  long other = 0, installed = 0;
  for (const int seed : {1, 2, 3, 4}) {
    RecedingHorizonController both(s, plan, {});
    const auto c = RunTicks(s, both, seed, 1500);
    other += c.other_side;
    installed += c.installed;
    RecedingHorizonController one(s, plan, off);
    EXPECT_EQ(RunTicks(s, one, seed, 1500).other_side, 0) << seed;
  }
  EXPECT_GT(other, 0);
  EXPECT_LE(other, installed);
}

// A result that arrives later than max_age after its request is refused, and counted.
TEST(RecedingHorizonController, RefusesAStaleReplan) {
  const Scenario s = Example("turn90");
  RecedingHorizonController::Options o;
  o.latency = 0.5;
  o.max_age = 0.3;
  RecedingHorizonController rhc(s, ReplanningPlan(s), o);
  const auto c = RunTicks(s, rhc, 2, 3000);
  EXPECT_EQ(c.installed, 0);
  EXPECT_GT(c.stale, 0);
}

// Runs one cell of the reference condition under `rhc`; returns the largest |E| among the ticks
// at which a re-plan was asked for, and the smallest.
std::pair<double, double> RunCell(const Scenario& s, RecedingHorizonController& rhc, int seed,
                                  int index, int ticks) {
  rhc.Reset(ContextFor(s));
  model::Plant plant(s, ticks * 1e-3 + 1.0);
  plant.Reset(model::DrawPlantCell(s, seed, index), s.start_field);
  double lo = std::numeric_limits<double>::infinity(), hi = 0.0;
  for (int k = 0; k < ticks && plant.status() == model::Plant::Status::kRunning; ++k) {
    const long before = rhc.counters().requested;
    const FieldVector e = rhc.Update(PlantMeasurement(plant));
    if (rhc.counters().requested > before) {
      lo = std::min(lo, e.norm());
      hi = std::max(hi, e.norm());
    }
    rhc.BackgroundWork();
    plant.Step(e);
  }
  return {lo, hi};
}

// A re-plan starts from the field just commanded, so it is asked for only when that field is
// one the plans may hold (TrackingScenario's |E| >= 0.6 E_max): while the tracker swings the
// field round through smaller magnitudes, the request waits.
TEST(RecedingHorizonController, AsksForAPlanOnlyFromAFieldWithinThePlansBounds) {
  const Scenario s = Example("zigzag5");
  RecedingHorizonController::Options o;
  RecedingHorizonController rhc(s, ReplanningPlan(s), o);
  const Scenario planned = TrackingScenario(s, o.reserve);
  long deferred = 0, requested = 0;
  for (int index = 0; index < 3; ++index) {
    const auto [lo, hi] = RunCell(s, rhc, 1, index, 3000);
    EXPECT_GE(lo, planned.field.min_magnitude * (1.0 - 1e-12)) << "cell " << index;
    EXPECT_LE(hi, planned.field.max_magnitude * (1.0 + 1e-12)) << "cell " << index;
    deferred += rhc.counters().deferred;
    requested += rhc.counters().requested;
  }
  EXPECT_GT(requested, 20);
  EXPECT_GT(deferred, 0) << "the case the rule is for did not arise";
}

// A re-plan that reaches its window's last waypoint more than max_delay later than the plan
// being followed is refused and counted; with max_delay = inf nothing is.
TEST(RecedingHorizonController, RefusesAReplanThatArrivesLaterThanThePlanItWouldReplace) {
  const Scenario s = Example("turn90");
  const model::FieldSchedule plan = ReplanningPlan(s);
  RecedingHorizonController::Options strict;
  strict.max_delay = 0.0;
  RecedingHorizonController::Options never = strict;
  never.max_delay = std::numeric_limits<double>::infinity();
  long strict_worse = 0, strict_installed = 0;
  for (int index = 0; index < 3; ++index) {
    RecedingHorizonController a(s, plan, strict);
    RunCell(s, a, 2, index, 3000);
    const auto c = a.counters();
    strict_worse += c.worse;
    strict_installed += c.installed;
    EXPECT_LE(c.installed + c.failed + c.stale + c.worse, c.requested);
    RecedingHorizonController b(s, plan, never);
    RunCell(s, b, 2, index, 3000);
    EXPECT_EQ(b.counters().worse, 0);
  }
  EXPECT_GT(strict_worse, 0);
  EXPECT_GT(strict_installed, 0) << "the first re-plan is always taken";
}

TEST(RecedingHorizonController, UpdateNeitherAllocatesNorThrows) {
  const Scenario s = Example("turn90");
  RecedingHorizonController rhc(s, ReplanningPlan(s), RecedingHorizonController::Options{});
  rhc.Reset(ContextFor(s));
  model::Plant plant(s, 8.0);
  plant.Reset(model::DrawPlantCell(s, 2, 0), s.start_field);
  long update_allocations = 0;
  for (int k = 0; k < 3000 && plant.status() == model::Plant::Status::kRunning; ++k) {
    static_assert(noexcept(rhc.Update(kProbe)));
    const long before = testing::AllocationCount();
    const FieldVector e = rhc.Update(PlantMeasurement(plant));
    update_allocations += testing::AllocationCount() - before;
    rhc.BackgroundWork();  // the solver's work: allocates, outside Update
    plant.Step(e);
  }
  EXPECT_GT(rhc.counters().installed, 0);
  EXPECT_EQ(update_allocations, 0);
}

TEST(RecedingHorizonController, ThreadedModeInstallsPlansWithoutBlockingUpdate) {
  const Scenario s = Example("turn90");
  RecedingHorizonController::Options o;
  o.threaded = true;
  o.deadline = 0.5;  // generous: the test machine is shared
  o.max_age = 1.0;
  RecedingHorizonController rhc(s, ReplanningPlan(s), o);
  rhc.Reset(ContextFor(s));
  model::Plant plant(s, 8.0);
  plant.Reset(model::DrawPlantCell(s, 2, 0), s.start_field);
  for (int k = 0; k < 3000 && plant.status() == model::Plant::Status::kRunning; ++k) {
    plant.Step(rhc.Update(PlantMeasurement(plant)));
    if (k % 100 == 0) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  EXPECT_GT(rhc.counters().requested, 0);
  EXPECT_GT(rhc.counters().installed + rhc.counters().failed + rhc.counters().stale, 0);
  EXPECT_EQ(plant.clipped_ticks(), 0);
}

}  // namespace
}  // namespace galvaplan::control
