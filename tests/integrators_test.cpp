// Integrators: observed order against a tight independent reference, full vs overdamped,
// jumps, events, outputs, and no allocation per step.
#include "galvaplan/model/integrators.hpp"

#include <gtest/gtest.h>

#include "allocation_counter.hpp"

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>
#include <numbers>

#include "reference_solution.hpp"

namespace galvaplan::model {
namespace {

using galvaplan::testing::ReferenceSolution;
constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kMicron = 1e-6;

double PositionError(const FullDynamics::State& a, const FullDynamics::State& b) {
  return std::hypot(a[0] - b[0], a[1] - b[1]);
}
double PositionError(const OverdampedDynamics::State& a, const OverdampedDynamics::State& b) {
  return std::hypot(a[0] - b[0], a[1] - b[1]);
}

TEST(ExponentialIntegrator, FourthOrderWhileTheSlowMotionDominates) {
  // A 60° turn at 5 V/cm over 2 s: the relative angle stays below the kink of F (78.5°), so the
  // forcing is smooth. Between 64 ms and 16 ms steps the truncation of the slow motion
  // dominates and the error falls as h⁴ (measured: orders 4.1 and 5.5).
  const FullDynamics dyn{CellParameters{}};
  const FieldSchedule field = FieldSchedule::Constant(FieldVector(500, 0));
  const FullDynamics::State q0 = FullDynamics::AtRest(0, 0, 60 * kDeg);
  SimulationOptions so;
  so.duration = 2.0;
  const FullDynamics::State ref = ReferenceSolution(dyn, q0, field, so.duration);
  double previous = 0.0;
  for (double h : {0.064, 0.032}) {
    const auto r = ExponentialIntegrator(dyn, {h}).Simulate(q0, field, so);
    const double error = PositionError(r.final_state, ref);
    if (previous > 0.0) {
      const double order = std::log2(previous / error);
      EXPECT_GT(order, 3.5) << "h = " << h;  // fourth order, with margin for a finite h
    }
    previous = error;
  }
}

TEST(ExponentialIntegrator, StiffFirstOrderTermIsBoundedAndConverges) {
  // Below ~10 ms a first-order term from the inertial lag of the heading (ω ≈ τ/D' is reached
  // after I/D' = 19 µs; the stages see it to O(h)) dominates: measured 2.7e-6 µm per ms of step
  // on this problem. Bound it, and check it still converges (halving h halves the error).
  const FullDynamics dyn{CellParameters{}};
  const FieldSchedule field = FieldSchedule::Constant(FieldVector(500, 0));
  const FullDynamics::State q0 = FullDynamics::AtRest(0, 0, 60 * kDeg);
  SimulationOptions so;
  so.duration = 2.0;
  const FullDynamics::State ref = ReferenceSolution(dyn, q0, field, so.duration);
  const double e4 =
      PositionError(ExponentialIntegrator(dyn, {4e-3}).Simulate(q0, field, so).final_state, ref);
  const double e1 =
      PositionError(ExponentialIntegrator(dyn, {1e-3}).Simulate(q0, field, so).final_state, ref);
  EXPECT_LT(e4, 1e-4 * kMicron);
  EXPECT_LT(e1, e4 / 2.5);  // first order would give 4×; allow for the reference's error
}

TEST(ExponentialIntegrator, MeetsTheFigure12AccuracyAtTheDefaultStep) {
  // The 3 s U-turn of Fig. 12 (4.1 V/cm, cell 33.6457° off the anode): ≤ 0.01 µm at 5 ms.
  const FullDynamics dyn{CellParameters{}};
  const FieldSchedule field = FieldSchedule::Constant(FieldVector(410, 0));
  const FullDynamics::State q0 = FullDynamics::AtRest(0, 0, (180 - 33.6457) * kDeg);
  SimulationOptions so;
  so.duration = 3.0;
  const FullDynamics::State ref = ReferenceSolution(dyn, q0, field, so.duration);
  const auto r = ExponentialIntegrator(dyn).Simulate(q0, field, so);
  EXPECT_LT(PositionError(r.final_state, ref), 0.01 * kMicron);
  EXPECT_EQ(r.steps, 600);
}

TEST(AdaptiveIntegrator, FifthOrderAtFixedSteps) {
  // With tolerances so loose that every step is accepted at max_step, the Dormand–Prince pair
  // is a fixed-step fifth-order method (measured orders 5.1, 5.6 between 0.4 s and 0.1 s).
  const OverdampedDynamics dyn{CellParameters{}};
  const FieldSchedule field = FieldSchedule::Constant(FieldVector(500, 0));
  const OverdampedDynamics::State x0(0, 0, 60 * kDeg);
  SimulationOptions so;
  so.duration = 2.0;
  const OverdampedDynamics::State ref = ReferenceSolution(dyn, x0, field, so.duration);
  double previous = 0.0;
  for (double h : {0.4, 0.2, 0.1}) {
    AdaptiveIntegrator::Options o;
    o.max_step = o.initial_step = h;
    o.relative_tolerance = o.heading_tolerance = 1e3;
    o.position_tolerance = 1.0;
    const auto r = AdaptiveIntegrator(dyn, o).Simulate(x0, field, so);
    EXPECT_EQ(r.steps, static_cast<long>(std::lround(2.0 / h)));
    const double error = PositionError(r.final_state, ref);
    if (previous > 0.0) {
      EXPECT_GT(std::log2(previous / error), 4.5) << h;
    }
    previous = error;
  }
}

TEST(OverdampedStepper, FifthOrderUnderARampedField) {
  // The field rotates and shrinks linearly over 1 s (a planner's ramp): fixed steps of the
  // stepper against Odeint at 1e-14, the field evaluated inside each step from its two ends.
  // The relative angle stays below the propulsion kink (78.5°), where the right-hand side is
  // smooth; across the kink the order drops (a 10 ms step then errs by ~2 nm per second).
  const OverdampedDynamics dyn{CellParameters{}};
  const FieldVector e0(500, 0), e1(250, 250);
  const FieldSchedule ramp({{0.0, e0}, {1.0, e1}});
  const OverdampedDynamics::State x0(0, 0, 60 * kDeg);
  const OverdampedDynamics::State ref = ReferenceSolution(dyn, x0, ramp, 1.0);
  const OverdampedStepper stepper(dyn);
  double previous = 0.0;
  for (int n : {4, 8, 16}) {
    OverdampedDynamics::State x = x0;
    const double h = 1.0 / n;
    for (int i = 0; i < n; ++i) {
      x = stepper.Step(x, e0 + (i * h) * (e1 - e0), e0 + ((i + 1) * h) * (e1 - e0), h);
    }
    const double error = PositionError(x, ref);
    if (previous > 0.0) {
      EXPECT_GT(std::log2(previous / error), 4.5) << n;
    }
    previous = error;
  }
  // At the planners' 10 ms step the error is far below a micrometre.
  OverdampedDynamics::State x = x0;
  for (int i = 0; i < 100; ++i) {
    x = stepper.Step(x, e0 + (i * 0.01) * (e1 - e0), e0 + ((i + 1) * 0.01) * (e1 - e0), 0.01);
  }
  EXPECT_LT(PositionError(x, ref), 1e-6 * kMicron);  // 1 pm
}

TEST(AdaptiveIntegrator, ErrorFollowsTheTolerance) {
  const OverdampedDynamics dyn{CellParameters{}};
  const FieldSchedule field = FieldSchedule::Constant(FieldVector(410, 0));
  const OverdampedDynamics::State x0(0, 0, (180 - 33.6457) * kDeg);
  SimulationOptions so;
  so.duration = 3.0;
  const OverdampedDynamics::State ref = ReferenceSolution(dyn, x0, field, so.duration);
  for (double tol : {1e-6, 1e-8, 1e-10}) {
    AdaptiveIntegrator::Options o;
    o.relative_tolerance = tol;
    o.position_tolerance = o.heading_tolerance = tol * 1e-2;
    const auto r = AdaptiveIntegrator(dyn, o).Simulate(x0, field, so);
    // Global error ≲ (a few hundred steps) × local tolerance on positions of ~2 mm.
    EXPECT_LT(PositionError(r.final_state, ref), 1e3 * tol * 2e-3) << tol;
  }
}

TEST(Integrators, FullAndOverdampedAgreeOnTheUTurn) {
  // The overdamped model drops the inertial lags: positions lag by at most v·M/D
  // (1652 µm/s × 0.139 ms = 0.23 µm) plus the heading lag φ̇·I/D' (≤ 3 rad/s × 18.5 µs) carried
  // over the turn at ≤ 1652 µm/s × 1.5 s: 0.14 µm. Bound: 0.5 µm over the whole path.
  const CellParameters p;
  const FullDynamics full(p);
  const OverdampedDynamics over(p);
  const FieldSchedule field = FieldSchedule::Constant(FieldVector(500, 0));
  SimulationOptions so;
  so.duration = 3.0;
  so.output_interval = 0.01;
  const auto a =
      ExponentialIntegrator(full).Simulate(FullDynamics::AtRest(0, 0, 165 * kDeg), field, so);
  const auto b = AdaptiveIntegrator(over).Simulate({0, 0, 165 * kDeg}, field, so);
  ASSERT_EQ(a.times.size(), b.times.size());
  double worst = 0.0;
  for (std::size_t i = 0; i < a.times.size(); ++i) {
    ASSERT_EQ(a.times[i], b.times[i]);
    worst = std::max(worst,
                     std::hypot(a.states[i][0] - b.states[i][0], a.states[i][1] - b.states[i][1]));
  }
  EXPECT_LT(worst, 0.5 * kMicron);
  EXPECT_GT(worst, 0.01 * kMicron);  // the models do differ: the lag is real
}

TEST(Integrators, JumpsAreHonouredExactly) {
  // The field flips from +X to +Y at t = 0.7 s (two rows at 0.7). Both integrators must match a
  // reference integrated piecewise, and the step grid must contain 0.7 exactly.
  const CellParameters p;
  const FieldSchedule field({{0.0, FieldVector(500, 0)},
                             {0.7, FieldVector(500, 0)},
                             {0.7, FieldVector(0, 500)},
                             {1.5, FieldVector(0, 500)}});
  SimulationOptions so;
  so.duration = 1.5;
  const FullDynamics full(p);
  const FullDynamics::State q0 = FullDynamics::AtRest(0, 0, 120 * kDeg);
  const auto a = ExponentialIntegrator(full).Simulate(q0, field, so);
  EXPECT_LT(PositionError(a.final_state, ReferenceSolution(full, q0, field, 1.5)), 1e-3 * kMicron);
  const OverdampedDynamics over(p);
  const OverdampedDynamics::State x0(0, 0, 120 * kDeg);
  const auto b = AdaptiveIntegrator(over).Simulate(x0, field, so);
  EXPECT_LT(PositionError(b.final_state, ReferenceSolution(over, x0, field, 1.5)), 1e-3 * kMicron);
  // Stepping across the jump instead (field evaluated at stage times on both sides) is far off:
  // the same schedule with the jump smeared over 1 ms differs by more than our error.
  const FieldSchedule smeared({{0.0, FieldVector(500, 0)},
                               {0.7, FieldVector(500, 0)},
                               {0.701, FieldVector(0, 500)},
                               {1.5, FieldVector(0, 500)}});
  const auto c = ExponentialIntegrator(full).Simulate(q0, smeared, so);
  EXPECT_GT(PositionError(c.final_state, a.final_state), 0.1 * kMicron);
}

TEST(Integrators, OutputsAreOnTheRequestedGrid) {
  const FullDynamics full{CellParameters{}};
  SimulationOptions so;
  so.duration = 1.0;
  so.output_interval = 0.1;
  const auto r = ExponentialIntegrator(full).Simulate(
      FullDynamics::AtRest(0, 0, 1.0), FieldSchedule::Constant(FieldVector(300, 0)), so);
  ASSERT_EQ(r.times.size(), 11u);
  for (std::size_t i = 0; i < r.times.size(); ++i)
    EXPECT_NEAR(r.times[i], 0.1 * i, 1e-12);
  EXPECT_EQ(r.states.back(), r.final_state);
}

TEST(Integrators, HeadingCrossingIsLocatedAccurately) {
  const FullDynamics full{CellParameters{}};
  const FieldSchedule field = FieldSchedule::Constant(FieldVector(500, 0));
  SimulationOptions so;
  so.duration = 5.0;
  so.events.push_back(SimulationEvent::HeadingCrossing(15 * kDeg, true));
  const auto coarse = ExponentialIntegrator(full, {0.01})
                          .Simulate(FullDynamics::AtRest(0, 0, 165 * kDeg), field, so);
  const auto fine = ExponentialIntegrator(full, {0.0005})
                        .Simulate(FullDynamics::AtRest(0, 0, 165 * kDeg), field, so);
  ASSERT_TRUE(coarse.stopped_by_event);
  ASSERT_EQ(coarse.events.size(), 1u);
  EXPECT_NEAR(coarse.events[0].pose.heading, 15 * kDeg, 1e-8);
  // Event time: the integrators' own error (1e-7 s here) dominates the 1e-9 s location tolerance.
  EXPECT_NEAR(coarse.final_time, fine.final_time, 1e-6);
  EXPECT_EQ(coarse.final_time, coarse.events[0].time);
}

TEST(Integrators, WithinRadiusFindsAGrazingPassBetweenSteps) {
  // At zero field the overdamped cell swims along +X at v0 exactly. A disc of radius 5.01 µm
  // centred 5 µm off the path is crossed over a chord of 0.63 µm, far shorter than a step.
  const CellParameters p;
  const OverdampedDynamics over(p);
  const double v0 = p.RegularSpeed();
  const Eigen::Vector2d centre(1000e-6, 5e-6);
  const double radius = 5.01e-6;
  SimulationOptions so;
  so.duration = 5.0;
  so.events.push_back(SimulationEvent::WithinRadius(centre, radius, true));
  const auto r = AdaptiveIntegrator(over).Simulate({0, 0, 0}, FieldSchedule(), so);
  ASSERT_TRUE(r.stopped_by_event);
  const double expected = (centre.x() - std::sqrt(radius * radius - 25e-12)) / v0;
  EXPECT_NEAR(r.final_time, expected, 1e-8);
  EXPECT_LT(r.steps, 100);  // the steps were long: the chord test found it
}

TEST(Integrators, DoNotAllocatePerStep) {
  const FullDynamics full{CellParameters{}};
  const OverdampedDynamics over{CellParameters{}};
  const FieldSchedule field = FieldSchedule::Constant(FieldVector(500, 0));
  auto count = [&](double duration) {
    SimulationOptions so;
    so.duration = duration;
    so.events.push_back(SimulationEvent::HeadingCrossing(-1.0, false));
    const ExponentialIntegrator a(full);
    const AdaptiveIntegrator b(over);
    const long before = galvaplan::testing::AllocationCount();
    const auto ra = a.Simulate(FullDynamics::AtRest(0, 0, 2.0), field, so);
    const auto rb = b.Simulate({0, 0, 2.0}, field, so);
    EXPECT_GT(ra.steps, 0);
    EXPECT_GT(rb.steps, 0);
    return galvaplan::testing::AllocationCount() - before;
  };
  // 0.1 s against 10 s: 100× the steps, the same allocations.
  EXPECT_EQ(count(0.1), count(10.0));
}

}  // namespace
}  // namespace galvaplan::model
