// The tracker's LQR through a response lag (tracking.hpp): the three-state Riccati pass of
// ReferencePath::Build against an independent discretization, and what it does in the loop.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <string>
#include <unsupported/Eigen/MatrixFunctions>

#include "galvaplan/control/closed_loop.hpp"
#include "galvaplan/control/receding_horizon.hpp"
#include "galvaplan/control/tracking.hpp"
#include "galvaplan/model/dynamics.hpp"
#include "galvaplan/model/field_schedule.hpp"
#include "galvaplan/model/plant.hpp"
#include "galvaplan/model/scenario_reader.hpp"
#include "galvaplan/optimal_control/collocation.hpp"
#include "galvaplan/planners/pipeline.hpp"

#ifndef GALVAPLAN_SOURCE_DIR
#define GALVAPLAN_SOURCE_DIR "."
#endif

namespace galvaplan::control {
namespace {

using model::FieldVector;
using model::Scenario;

Scenario Example(const std::string& name) {
  return model::ReadScenarioFile(std::string(GALVAPLAN_SOURCE_DIR) + "/examples/scenarios/" + name +
                                 ".yaml");
}

// `field` held from t = 0 to `duration`.
model::FieldSchedule Held(const FieldVector& field, double duration) {
  return model::FieldSchedule({{0.0, field}, {duration, field}});
}

// The steady-state gain of the lagged error model, computed independently of ReferencePath:
// the continuous model ẋ = A_c x + B_c u, x = (e_y, e_φ, u_c), A_c = [0 v 0; 0 0 1; 0 0 −1/τ],
// B_c = (0, 0, 1/τ), discretized under a held input by the matrix exponential of
// [A_c B_c; 0 0] h, and the Riccati recursion iterated until it stops moving.
Eigen::RowVector3d SteadyStateGain(double v, double tau, double h,
                                   const ReferencePath::Weights& w) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Zero();
  m(0, 1) = v;
  m(1, 2) = 1.0;
  m(2, 2) = -1.0 / tau;
  m(2, 3) = 1.0 / tau;
  const Eigen::Matrix4d e = (m * h).exp();
  const Eigen::Matrix3d A = e.topLeftCorner<3, 3>();
  const Eigen::Vector3d B = e.topRightCorner<3, 1>();
  const Eigen::Matrix3d Q =
      Eigen::Vector3d(1.0 / (w.cross_track * w.cross_track), 1.0 / (w.heading * w.heading), 0.0)
          .asDiagonal() *
      h;
  const double R = h / (w.turn_rate * w.turn_rate);
  Eigen::Matrix3d P = Q;
  Eigen::RowVector3d K = Eigen::RowVector3d::Zero();
  for (int k = 0; k < 200000; ++k) {
    const Eigen::RowVector3d next = (B.transpose() * P * A) / (R + B.dot(P * B));
    P = Q + A.transpose() * P * (A - B * next);
    P = 0.5 * (P + P.transpose()).eval();
    const bool settled = (next - K).norm() <= 1e-13 * next.norm();
    K = next;
    if (settled) break;
  }
  return K;
}

// A cell swimming straight under a constant field along its axis: the reference's speed is
// constant, and its first sample, 8 s from the end, has the steady-state gain.
TEST(ReferencePath, TheLaggedRiccatiPassGivesTheDiscretizedLaggedModelsGain) {
  const Scenario s = Example("straight");
  const double m = 0.8 * s.field.max_magnitude;
  const model::FieldSchedule plan =
      Held(m * FieldVector(std::cos(s.start.heading), std::sin(s.start.heading)), 6.0);
  const ReferencePath::Weights weights;
  const double h = 2e-3;
  // 0.3 s (the closed form) and 5 s (a h / τ_m below 1e-3: the series).
  for (double tau : {0.3, 5.0}) {
    ReferencePath ref;
    ref.Build(s.cell, s.start, plan, h, 2.0, weights, nullptr, 0.0, FieldVector::Zero(), tau);
    const ReferencePath::Sample& first = ref.samples().front();
    const Eigen::RowVector3d expected = SteadyStateGain(first.speed, tau, h, weights);
    // The two discretizations agree to rounding (≲ 1e-12 relative); the backward pass has
    // converged over 8 s to far below that.
    constexpr double kGainRelTol = 1e-7;
    EXPECT_NEAR(first.gain_y, expected[0], kGainRelTol * std::abs(expected[0])) << "τ " << tau;
    EXPECT_NEAR(first.gain_phi, expected[1], kGainRelTol * std::abs(expected[1])) << "τ " << tau;
    EXPECT_NEAR(first.gain_rate, expected[2], kGainRelTol * std::abs(expected[2])) << "τ " << tau;
  }
}

// As the lag vanishes the third state follows its input at once, and the gains on the two
// path-frame errors become the lag-free pass's.
TEST(ReferencePath, TheLaggedGainsBecomeTheLagFreeOnesAsTheLagVanishes) {
  const Scenario s = Example("straight");
  const double m = 0.8 * s.field.max_magnitude;
  const model::FieldSchedule plan =
      Held(m * FieldVector(std::cos(s.start.heading), std::sin(s.start.heading)), 3.0);
  ReferencePath lag_free, lagged;
  lag_free.Build(s.cell, s.start, plan, 2e-3, 1.0, {});
  lagged.Build(s.cell, s.start, plan, 2e-3, 1.0, {}, nullptr, 0.0, FieldVector::Zero(), 1e-6);
  const ReferencePath::Sample& a = lag_free.samples().front();
  const ReferencePath::Sample& b = lagged.samples().front();
  // A lag of 1 µs against a 2 ms step: the held input reaches the cell within e^(−2000) of at
  // once, and its 1 µs of delay moves the gains by O(τ/h) = 5e-4.
  constexpr double kVanishingLagRelTol = 2e-3;
  EXPECT_NEAR(b.gain_y, a.gain_y, kVanishingLagRelTol * a.gain_y);
  EXPECT_NEAR(b.gain_phi, a.gain_phi, kVanishingLagRelTol * a.gain_phi);
  EXPECT_NEAR(b.gain_rate, 0.0,
              1e-3);  // the acting rate is the commanded one: nothing to feed back
  EXPECT_EQ(a.gain_rate, 0.0);
}

TEST(ReferencePath, RefusesANegativeOrNaNFeedbackLag) {
  const Scenario s = Example("straight");
  const model::FieldSchedule plan = Held(FieldVector(400.0, 0.0), 1.0);
  ReferencePath ref;
  EXPECT_THROW(
      ref.Build(s.cell, s.start, plan, 2e-3, 1.0, {}, nullptr, 0.0, FieldVector::Zero(), -0.1),
      std::invalid_argument);
  EXPECT_THROW(ref.Build(s.cell, s.start, plan, 2e-3, 1.0, {}, nullptr, 0.0, FieldVector::Zero(),
                         std::nan("")),
               std::invalid_argument);
}

// The tracker alone on the straight example under the reference condition with a 300 ms lag:
// how many of 40 seeded cells it takes through with its options set by `set`.
int StraightCellsThroughALag(const std::function<void(TrackingController::Options&)>& set) {
  Scenario s = Example("straight");
  s.plant.response_lag = 0.3;
  const planners::PlanResult plan = planners::Plan(TrackingScenario(s), planners::PlanOptions{});
  EXPECT_TRUE(plan.summary.IsSuccess()) << plan.summary.message;
  ClosedLoopOptions o;
  o.cells = 40;
  o.seed = 1;
  TrackingController::Options t;
  t.plan_cell = TrackingScenario(s).cell;
  set(t);
  const model::FieldSchedule schedule = plan.schedule;
  const ClosedLoopSummary r = RunClosedLoop(
      s, [schedule, t] { return std::make_unique<TrackingController>(schedule, t); }, o);
  EXPECT_EQ(r.clipped_ticks, 0);
  return r.succeeded;
}

// The LQR designed for the lead's τ_m takes more cells through than the lag-free one (18
// against 12 when measured; docs/control.md).
TEST(TrackingController, ALagAwareLqrTakesMoreCellsThroughAResponseLag) {
  const int aware = StraightCellsThroughALag([](TrackingController::Options&) {});
  const int lag_free = StraightCellsThroughALag(
      [](TrackingController::Options& t) { t.lag_aware_feedback = false; });
  EXPECT_GE(aware, lag_free + 3) << aware << " against " << lag_free;
}

// The lead takes more cells through than commanding the target itself (18 against 8 when
// measured, the LQR designed for the lag either way).
TEST(TrackingController, LeadsTheFieldThroughAResponseLag) {
  const int lead = StraightCellsThroughALag([](TrackingController::Options&) {});
  const int none =
      StraightCellsThroughALag([](TrackingController::Options& t) { t.lag_settling_time = 0.0; });
  EXPECT_GE(lead, none + 3) << lead << " against " << none;
}

// Through a lag each lag-free re-plan starts from the field the cell acts on (its magnitude
// inside the plans' bounds), not from the lead's command; with replan_from_acting_field off,
// from the command. Read off the installed references' first samples.
TEST(RecedingHorizonController, ReplansThroughALagFromTheFieldTheCellActsOn) {
  Scenario s = Example("turn90");
  s.plant.response_lag = 0.3;
  const planners::PlanResult plan =
      planners::Plan(TrackingScenario(s, ReplanningReserve()), planners::PlanOptions{});
  ASSERT_TRUE(plan.summary.IsSuccess()) << plan.summary.message;
  const Scenario planned = TrackingScenario(s, ReplanningReserve());
  for (const bool from_acting : {true, false}) {
    RecedingHorizonController::Options o;
    o.replan_from_acting_field = from_acting;
    RecedingHorizonController rhc(s, plan.schedule, o);
    rhc.Reset(PlantContext(s));
    model::Plant plant(s, 4.0);
    plant.Reset(model::DrawPlantCell(s, 1, 0), s.start_field);
    double expected = 0.0, other = 0.0;  // |start field| of the request in flight, and the other
    int checked = 0, distinct = 0;
    for (int k = 0; k < 1500 && plant.status() == model::Plant::Status::kRunning; ++k) {
      const auto before = rhc.counters();
      const FieldVector e = rhc.Update(PlantMeasurement(plant));
      const auto after = rhc.counters();
      if (after.installed > before.installed) {
        const double m = rhc.tracker().reference().samples().front().magnitude;
        EXPECT_NEAR(m, expected, 1e-9 * expected) << "tick " << k;
        ++checked;
        if (std::abs(expected - other) > 1e-3 * expected) ++distinct;
      }
      if (after.requested > before.requested) {
        const double acting = std::clamp(rhc.tracker().acting_field().norm(),
                                         planned.field.min_magnitude, planned.field.max_magnitude);
        expected = from_acting ? acting : e.norm();
        other = from_acting ? e.norm() : acting;
      }
      rhc.BackgroundWork();
      plant.Step(e);
    }
    EXPECT_GT(checked, 3) << "from the acting field: " << from_acting;
    EXPECT_GT(distinct, 0) << "the two fields never differed";
  }
}

}  // namespace
}  // namespace galvaplan::control
