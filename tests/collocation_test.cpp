// The collocation solver: exact derivatives (against finite differences and Ipopt's checker),
// and solutions of the example cases, each verified on the full model.
#include "galvaplan/optimal_control/collocation.hpp"

#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>
#include <random>

#include "galvaplan/model/analysis.hpp"
#include "galvaplan/model/integrators.hpp"
#include "galvaplan/model/ludloff_forces.hpp"
#include "galvaplan/model/scenario_reader.hpp"
#include "galvaplan/model/verification.hpp"
#include "guess_path.hpp"
#include "initial_guess.hpp"
#include "mesh_refinement.hpp"
#include "test_support.hpp"
#include "transcription.hpp"

namespace galvaplan::optimal_control {
namespace {

using Options = CollocationSolver::Options;
using Termination = CollocationSolver::Summary::Termination;
using galvaplan::testing::kRichardsonRelTol;
using galvaplan::testing::RichardsonDifference;

model::Scenario Example(const std::string& name) {
  return model::ReadScenarioFile(std::string(GALVAPLAN_SOURCE_DIR) + "/examples/scenarios/" + name);
}

// A rich scenario for derivative checks: obstacle, heading window, rate limit, time bound.
model::Scenario Rich(model::Objective objective) {
  model::Scenario s = Example("obstacle.yaml");
  s.waypoints[0].heading = 0.3;
  s.waypoints.push_back({Eigen::Vector2d(2500e-6, 500e-6), 40e-6, std::nullopt, 0.3});
  s.objective = objective;
  s.max_duration = 20.0;
  return s;
}

// A plausible, non-special point: a guess-like path with noise on every variable.
Eigen::VectorXd RandomPoint(const detail::Transcription& t, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::VectorXd z(t.num_variables());
  for (int j = 0; j < t.nodes(); ++j) {
    const double s = static_cast<double>(j) / (t.nodes() - 1);
    z[detail::Transcription::Index(j, 0)] = 2.0 * s + 0.1 * u(rng);
    z[detail::Transcription::Index(j, 1)] = 0.3 * std::sin(3 * s) + 0.1 * u(rng);
    z[detail::Transcription::Index(j, 2)] = 0.5 * u(rng);
    z[detail::Transcription::Index(j, 3)] = 3.0 + u(rng);
    z[detail::Transcription::Index(j, 4)] = 2.0 * u(rng);
  }
  for (int k = 0; k < t.legs(); ++k)
    z[t.DurationIndex(k)] = 1.5 + 0.5 * u(rng);
  if (t.lagged()) {  // an applied field off the acting one
    for (int j = 0; j < t.nodes(); ++j) {
      z[t.AppliedIndex(j, 0)] = 3.0 + u(rng);
      z[t.AppliedIndex(j, 1)] = 2.0 * u(rng);
    }
  }
  if (t.has_sway()) {  // node times near, not on, their durations' (a point off the time rows)
    t.FillNodeTimes(z);
    for (int j = 1; j < t.nodes(); ++j)
      z[t.TimeIndex(j)] += 0.05 * u(rng);
  }
  return z;
}

// The model variants: 0 the nominal model, 1 a planned sway, 2 a planned sway and a response lag.
class Derivatives
    : public ::testing::TestWithParam<std::tuple<Options::Scheme, model::Objective, int>> {};

TEST_P(Derivatives, JacobianAndHessianMatchFiniteDifferences) {
  Options o;
  o.scheme = std::get<0>(GetParam());
  model::Scenario s = Rich(std::get<1>(GetParam()));
  s.turn_rate_fraction = 0.9;          // the turn-rate rows too
  if (std::get<2>(GetParam()) >= 1) {  // the paper's sway, at a phase off its symmetries
    s.planned_sway = model::SwayParameters{};
    s.planned_sway->phase = 0.7;
  }
  // A lag of the order of the intervals (h/τ ≈ 0.5–4 on these meshes: the closed forms of the
  // hold's weights) and, for the refined mesh's shortest intervals, below it.
  if (std::get<2>(GetParam()) == 2) s.planned_response_lag = 0.3;
  // A uniform mesh and a refined, non-uniform one (h = T · fraction per interval).
  const detail::Transcription uniform(s, o, 4);
  const detail::Transcription refined(s, o, {{0.1, 0.2, 0.3, 0.4}, {0.5, 0.25, 0.125, 0.125}});
  // With the lag, an interval of h/τ ≈ 0.005 too: the hold's weights by their series there.
  const detail::Transcription short_first(s, o, {{0.001, 0.999}, {0.5, 0.5}});
  std::vector<const detail::Transcription*> meshes = {&uniform, &refined};
  if (s.planned_response_lag > 0.0) meshes.push_back(&short_first);
  for (const detail::Transcription* mesh : meshes) {
    const detail::Transcription& t = *mesh;
    const int n = t.num_variables(), m = t.num_constraints();
    for (unsigned seed : {1u, 2u}) {
      const Eigen::VectorXd z = RandomPoint(t, seed);
      // Dense analytic Jacobian and Lagrangian Hessian from the sparse values.
      Eigen::VectorXd jv, hv, grad;
      t.JacobianValues(z, jv);
      Eigen::MatrixXd J = Eigen::MatrixXd::Zero(m, n);
      for (std::size_t k = 0; k < t.JacobianStructure().size(); ++k) {
        J(t.JacobianStructure()[k].first, t.JacobianStructure()[k].second) +=
            jv[static_cast<Eigen::Index>(k)];
      }
      std::mt19937 rng(seed + 10);
      std::uniform_real_distribution<double> u(-1.0, 1.0);
      Eigen::VectorXd lambda(m);
      for (int r = 0; r < m; ++r)
        lambda[r] = u(rng);
      const double sigma = 0.7;
      t.HessianValues(z, sigma, lambda, hv);
      Eigen::MatrixXd H = Eigen::MatrixXd::Zero(n, n);
      for (std::size_t k = 0; k < t.HessianStructure().size(); ++k) {
        const auto [r, c] = t.HessianStructure()[k];
        ASSERT_GE(r, c);
        H(r, c) += hv[static_cast<Eigen::Index>(k)];
        if (r != c) H(c, r) += hv[static_cast<Eigen::Index>(k)];
      }
      t.ObjectiveGradient(z, grad);
      for (int i = 0; i < n; ++i) {
        // ∂g/∂z_i and ∂f/∂z_i by differences of the values.
        const Eigen::VectorXd dg = RichardsonDifference(
            [&](const Eigen::VectorXd& v) {
              Eigen::VectorXd g;
              t.Constraints(v, g);
              return g;
            },
            z, i, 1.0);
        for (int r = 0; r < m; ++r) {
          ASSERT_NEAR(J(r, i), dg[r], kRichardsonRelTol * (1.0 + std::abs(dg[r])))
              << "Jacobian row " << r << " column " << i;
        }
        const auto df = RichardsonDifference(
            [&](const Eigen::VectorXd& v) { return Eigen::VectorXd::Constant(1, t.Objective(v)); },
            z, i, 1.0);
        ASSERT_NEAR(grad[i], df[0], kRichardsonRelTol * (1.0 + std::abs(df[0])))
            << "gradient " << i;
        // Column i of the Hessian: differences of σ∇f + Jᵀλ (both analytic, checked above).
        const Eigen::VectorXd dl = RichardsonDifference(
            [&](const Eigen::VectorXd& v) {
              Eigen::VectorXd gf, values;
              t.ObjectiveGradient(v, gf);
              t.JacobianValues(v, values);
              Eigen::VectorXd out = sigma * gf;
              for (std::size_t k = 0; k < t.JacobianStructure().size(); ++k) {
                const auto [r, c] = t.JacobianStructure()[k];
                out[c] += lambda[r] * values[static_cast<Eigen::Index>(k)];
              }
              return out;
            },
            z, i, 1.0);
        for (int r = 0; r < n; ++r) {
          ASSERT_NEAR(H(r, i), dl[r], kRichardsonRelTol * (1.0 + std::abs(dl[r])))
              << "Hessian row " << r << " column " << i;
        }
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Schemes, Derivatives,
                         ::testing::Combine(::testing::Values(Options::Scheme::kTrapezoidal,
                                                              Options::Scheme::kHermiteSimpson),
                                            ::testing::Values(model::Objective::kMinTime,
                                                              model::Objective::kMinEnergy),
                                            ::testing::Values(0, 1, 2)));

TEST(CollocationSolver, IpoptsDerivativeCheckerIsClean) {
  Options o;
  o.intervals_per_leg = 4;
  o.check_derivatives = true;
  o.max_iterations = 1;
  o.max_refinements = 0;
  const auto r = CollocationSolver(o).Solve(Example("turn90.yaml"));
  ASSERT_TRUE(r.summary.derivative_check_passed.has_value());
  EXPECT_TRUE(*r.summary.derivative_check_passed);
}

void ExpectVerifiedWithinLimits(const model::Scenario& s, const CollocationSolver::Result& r) {
  EXPECT_TRUE(r.summary.IsSuccess()) << r.summary.FullReport() << r.verification.FullReport();
  EXPECT_TRUE(r.verification.passed) << r.verification.FullReport();
  if (s.field.max_rate) {
    EXPECT_LE(r.verification.peak_rate, *s.field.max_rate * (1 + 1e-9));
  }
  EXPECT_LE(r.verification.max_field, s.field.max_magnitude * (1 + 1e-9));
}

TEST(CollocationSolver, StraightLegIsBetweenTheAlignedAndTheOffAxisSpeed) {
  // Minimum time under the rate limit: never slower than swimming aligned at E_max (the
  // straight-leg guess, feasible), never faster than the off-axis maximum speed 1651.6 µm/s.
  const model::Scenario s = Example("straight.yaml");
  const auto r = CollocationSolver().Solve(s);
  ExpectVerifiedWithinLimits(s, r);
  const double distance = 1000e-6 - (1 - 0.2) * 25e-6;  // to the shrunk disc's edge
  const double aligned = model::TerminalSpeed(s.cell, 0.0, 500.0);
  double fastest = 0.0;
  for (int i = 0; i <= 1800; ++i) {
    fastest = std::max(fastest, model::TerminalSpeed(s.cell, i * std::numbers::pi / 1800, 500.0));
  }
  EXPECT_LE(r.summary.duration, distance / aligned + 1e-3);
  EXPECT_GE(r.summary.duration, distance / fastest);
}

class ExampleScenarios : public ::testing::TestWithParam<const char*> {};

TEST_P(ExampleScenarios, AreSolvedAndVerifiedWithinTheRateLimit) {
  const model::Scenario s = Example(GetParam());
  ExpectVerifiedWithinLimits(s, CollocationSolver().Solve(s));
}

INSTANTIATE_TEST_SUITE_P(Examples, ExampleScenarios,
                         ::testing::Values("turn90.yaml", "uturn.yaml", "zigzag5.yaml",
                                           "obstacle.yaml", "narrow_chamber.yaml", "wall.yaml"));

// A plan made with the paper's sway (Sec. 3.5) at a known phase is verified on the swaying
// model, where the plan made without it misses: the sway turns the axis by up to ±63°.
class SwayingScenarios : public ::testing::TestWithParam<std::tuple<const char*, double>> {};

TEST_P(SwayingScenarios, ArePlannedAndVerifiedOnTheSwayingModel) {
  model::Scenario s = Example(std::get<0>(GetParam()));
  model::Scenario swaying = s;
  swaying.planned_sway = model::SwayParameters{};
  swaying.planned_sway->phase = std::get<1>(GetParam());
  const auto r = CollocationSolver().Solve(swaying);
  ExpectVerifiedWithinLimits(swaying, r);
  const auto nominal = CollocationSolver().Solve(s);
  ASSERT_TRUE(nominal.verification.passed);
  EXPECT_FALSE(model::VerifySchedule(swaying, nominal.schedule).passed)
      << "the nominal plan should not survive the sway it ignores";
}

INSTANTIATE_TEST_SUITE_P(Examples, SwayingScenarios,
                         ::testing::Combine(::testing::Values("straight.yaml", "turn90.yaml",
                                                              "obstacle.yaml"),
                                            ::testing::Values(0.0, 2.0, 4.0)));

// The relative angle at which |τ| peaks at E_max and the turn rate there, |τ|/D' (Eq. 5), by
// golden-section search (|τ| is unimodal on (0, π)): independent of the transcription's grid.
struct TorquePeak {
  double angle = 0.0, rate = 0.0;
};
TorquePeak FindTorquePeak(const model::Scenario& s) {
  const model::LudloffForces forces(s.cell);
  const double drag = s.cell.RotationalDrag();
  const auto rate_at = [&](double angle) {
    return std::abs(
               forces.Evaluate(std::cos(angle), std::sin(angle), s.field.max_magnitude).torque) /
           drag;
  };
  double lo = 0.1, hi = std::numbers::pi - 0.1;
  const double golden = (std::sqrt(5.0) - 1.0) / 2.0;
  for (int k = 0; k < 200; ++k) {
    const double a = hi - golden * (hi - lo), b = lo + golden * (hi - lo);
    if (rate_at(a) < rate_at(b)) {
      lo = a;
    } else {
      hi = b;
    }
  }
  return {0.5 * (lo + hi), rate_at(0.5 * (lo + hi))};
}

// A turn-rate bound (Scenario::turn_rate_fraction) holds along the plan and binds on a turn:
// the cell's |φ̇|, simulated under the plan's field on the overdamped model, stays within the
// fraction of the peak at each instant's |E| (the peak found independently, by golden-section
// search on the torque of Eq. 5), reaches near it, and the plan is longer than the unbounded one.
TEST(CollocationSolver, TurnRateBoundHoldsAlongThePlanAndBindsOnATurn) {
  model::Scenario s = Example("turn90.yaml");
  const auto free_plan = CollocationSolver().Solve(s);
  ASSERT_TRUE(free_plan.verification.passed) << free_plan.summary.FullReport();
  constexpr double kFraction = 0.8;
  s.turn_rate_fraction = kFraction;
  const auto r = CollocationSolver().Solve(s);
  ExpectVerifiedWithinLimits(s, r);
  EXPECT_GT(r.summary.duration, free_plan.summary.duration + 1e-3);

  const TorquePeak peak = FindTorquePeak(s);
  const double peak_per_gain = peak.rate / (1.0 + s.cell.beta * s.field.max_magnitude);

  const model::OverdampedDynamics dyn(s.cell);
  model::SimulationOptions so;
  so.duration = r.schedule.Duration();
  so.output_interval = 1e-3;
  const auto sim = model::AdaptiveIntegrator(dyn).Simulate(
      model::OverdampedDynamics::State(s.start.x, s.start.y, s.start.heading), r.schedule, so);
  double worst = 0.0, worst_time = 0.0;
  for (std::size_t k = 0; k < sim.times.size(); ++k) {
    const model::FieldVector e = r.schedule.FieldAt(sim.times[k]);
    const double gain = 1.0 + s.cell.beta * e.norm();
    const double share = std::abs(dyn.Rates(sim.states[k][2], e)[2]) / (gain * peak_per_gain);
    if (share > worst) {
      worst = share;
      worst_time = sim.times[k];
    }
  }
  SCOPED_TRACE("the fastest turn at t = " + std::to_string(worst_time) + " s");
  // The rows bound the nodes only: between two nodes (~0.05 s apart here) the axis turns
  // toward the field's linear path and the relative angle drifts toward the torque's peak, where
  // |τ| is flat; measured 0.83 on this plan. Allowed: 5 % of the peak.
  constexpr double kBetweenNodes = 0.05;
  EXPECT_LE(worst, kFraction + kBetweenNodes);
  // A minimum-time 90° turn turns as fast as it may.
  constexpr double kBinds = 0.05;
  EXPECT_GE(worst, kFraction - kBinds);
}

// A re-plan starts from the field the tracker left, which may turn the cell at its peak, inside
// the band a turn-rate bound excludes: the start itself is not bounded, and the plan swings the
// field out of the band, on either side of the axis, at the re-planner's bound (0.95: its
// turn_rate_reserve, ReplanningReserve()). Turning away from the waypoint (side −1) is the hard
// case: unbounded it takes two solves and ~260 iterations; under a bound of 0.9 it stops at the
// 300-iteration cap (docs/control.md, "The turn-rate reserve").
TEST(CollocationSolver, AReplanThatStartsTurningAtThePeakPlansUnderATurnRateBound) {
  model::Scenario s = Example("turn90.yaml");
  s.turn_rate_fraction = 0.95;
  const TorquePeak peak = FindTorquePeak(s);
  const model::OverdampedDynamics dyn(s.cell);
  for (double side : {1.0, -1.0}) {
    const double angle = s.start.heading + side * peak.angle;
    s.start_field = s.field.max_magnitude * model::FieldVector(std::cos(angle), std::sin(angle));
    constexpr double kAtThePeak = 0.999;
    ASSERT_GE(std::abs(dyn.Rates(s.start.heading, *s.start_field)[2]), kAtThePeak * peak.rate);
    ExpectVerifiedWithinLimits(s, CollocationSolver().Solve(s));
  }
}

// A response lag of 0.3 s (the controllers' envelope): the cell acts on E_c, Ė_c = (E_a − E_c)/τ.
// A plan made for it verifies through the lag — from a free start, where the cell acts on no
// field at first, and from a re-plan's start, whose acting field still lags its applied one —
// while the lag-free plan, verified through the same lag, misses the turn.
TEST(CollocationSolver, APlanForALaggedCellVerifiesThroughTheLag) {
  model::Scenario s = Example("turn90.yaml");
  const auto free_plan = CollocationSolver().Solve(s);
  ASSERT_TRUE(free_plan.summary.IsSuccess()) << free_plan.summary.FullReport();
  s.planned_response_lag = 0.3;
  EXPECT_FALSE(model::VerifySchedule(s, free_plan.schedule).passed);
  const auto lagged = CollocationSolver().Solve(s);
  ExpectVerifiedWithinLimits(s, lagged);
  // Waiting for the field costs time: the lagged plan is longer.
  EXPECT_GT(lagged.summary.duration, free_plan.summary.duration);

  const double angle = s.start.heading + 0.5;
  s.start_field = s.field.max_magnitude * model::FieldVector(std::cos(angle), std::sin(angle));
  s.start_acting_field = 0.5 * s.field.max_magnitude * model::FieldVector(1.0, 0.0);
  const auto replan = CollocationSolver().Solve(s);
  ExpectVerifiedWithinLimits(s, replan);
  EXPECT_EQ(replan.schedule.rows().front().field, *s.start_field);
}

// The acting field of a ramp through a first-order lag, against its closed form
// y(t) = a + b (t − τ) + (y0 − a + b τ) e^(−t/τ), then held: y → the last field.
TEST(ActingFieldSchedule, FollowsARampThroughTheLagExactly) {
  const double tau = 0.2, a = 100.0, b = 300.0, y0 = -50.0;
  const model::FieldSchedule ramp(
      {{0.0, model::FieldVector(a, 0.0)}, {0.5, model::FieldVector(a + b * 0.5, -a)}});
  const model::FieldSchedule acting =
      model::ActingFieldSchedule(ramp, tau, model::FieldVector(y0, 0.0), 1e-3, 3.0);
  // Rows at most a step apart, exact at each (only round-off): 1e-9 of the field's scale.
  constexpr double kExact = 1e-9 * 500.0;
  for (double t : {0.0, 0.1, 0.2345, 0.5}) {
    const double x = a + b * (t - tau) + (y0 - a + b * tau) * std::exp(-t / tau);
    const double y = -a * (t / 0.5) - a * (-tau / 0.5) * (1.0 - std::exp(-t / tau));
    const model::FieldVector e = acting.FieldAt(t);
    // Between rows the acting field is linear to within step² |Ë_c| / 8 ≤ 1e-6 · 2000 / 8.
    constexpr double kBetweenRows = 1e-6 * 2000.0 / 8.0;
    EXPECT_NEAR(e.x(), x, kExact + kBetweenRows) << "t = " << t;
    EXPECT_NEAR(e.y(), y, kExact + kBetweenRows) << "t = " << t;
  }
  // Held after the ramp: 2.5 s = 12.5 τ later it has settled on the last field.
  EXPECT_NEAR(acting.FieldAt(3.0).x(), a + b * 0.5, 1e-4 * (a + b * 0.5));
  EXPECT_NEAR(acting.Duration(), 3.0, 1e-12);
  // Cut short inside the ramp: the same field up to the cut, and no rows beyond it.
  const model::FieldSchedule cut =
      model::ActingFieldSchedule(ramp, tau, model::FieldVector(y0, 0.0), 1e-3, 0.3);
  EXPECT_NEAR(cut.Duration(), 0.3, 1e-12);
  for (double t : {0.1, 0.2345, 0.3})
    EXPECT_NEAR((cut.FieldAt(t) - acting.FieldAt(t)).norm(), 0.0, kExact) << "t = " << t;
}

// A lagged schedule longer than verification's 60 s segments is verified segment by segment,
// the acting field carried across: the same path as one simulation under the whole acting
// field, to the integrator's round-off (the segments restart from the exact state).
TEST(ActingFieldSchedule, VerificationCarriesTheLagAcrossItsSegments) {
  model::Scenario s = Example("straight.yaml");
  s.chamber.reset();
  s.waypoints = {{Eigen::Vector2d(0.0, 1.0), 25e-6, std::nullopt, 0.3}};  // never reached
  s.max_duration.reset();
  s.planned_response_lag = 0.3;
  // 130 s: turning fields through three segments, a field change right at 60 s.
  std::vector<model::FieldSchedule::Row> rows;
  for (int k = 0; k <= 130; ++k) {
    const double a = 0.7 * std::sin(0.3 * k);
    rows.push_back({static_cast<double>(k), 400.0 * model::FieldVector(std::cos(a), std::sin(a))});
  }
  const model::FieldSchedule schedule(rows);
  const model::VerificationReport rep = model::VerifySchedule(s, schedule);
  const model::FieldSchedule whole =
      model::ActingFieldSchedule(schedule, 0.3, s.StartActingField(), 1e-3, schedule.Duration());
  model::SimulationOptions so;
  so.duration = schedule.Duration();
  so.output_interval = 1.0;
  const auto direct = model::ExponentialIntegrator(model::FullDynamics(s.cell), {1e-3})
                          .Simulate(model::InitialFullState(s), whole, so);
  constexpr double kCarried = 1e-9;  // m over ~0.1 m of path: round-off, not the lag
  EXPECT_NEAR(rep.trajectory.final_state[0], direct.final_state[0], kCarried);
  EXPECT_NEAR(rep.trajectory.final_state[1], direct.final_state[1], kCarried);
}

TEST(CollocationSolver, TrapezoidalSchemeAlsoSolvesTheZigzag) {
  Options o;
  o.scheme = Options::Scheme::kTrapezoidal;
  const model::Scenario s = Example("zigzag5.yaml");
  ExpectVerifiedWithinLimits(s, CollocationSolver(o).Solve(s));
}

TEST(CollocationSolver, GuessGoesRoundTheFreeSideOfAnObstacle) {
  // The obstacle example with a second disc on the left detour's corner: the default guess
  // must go round the right side (before it went left, through the second disc, and Ipopt
  // stopped at its iteration limit).
  model::Scenario s = Example("obstacle.yaml");
  s.obstacles.push_back({Eigen::Vector2d(1000e-6, 480e-6), 250e-6});
  const auto r = CollocationSolver().Solve(s);
  ExpectVerifiedWithinLimits(s, r);
  for (const auto& state : r.verification.trajectory.states) {
    if (std::abs(state[0] - 1000e-6) < 50e-6) {
      EXPECT_LT(state[1], 0.0);  // passes below
    }
  }
}

// The straight legs round the obstacle example's disc: by default on the left (the segment runs
// through the centre, which gives no side), on either side when asked; FirstLegSide reads the
// side back off each guess, and finds no choice where one side is walled off (the wall example)
// or nothing is in the way (turn90).
TEST(CollocationSolver, GuessGoesRoundAnObstacleOnTheSideAskedFor) {
  const model::Scenario s = Example("obstacle.yaml");
  const Options o;
  const detail::Transcription t(s, o, 20);
  const Eigen::Vector2d from(s.start.x, s.start.y), to = s.waypoints[0].position;
  const auto plain = detail::LegPolyline(s, from, to, o.obstacle_margin);
  const auto left = detail::LegPolyline(s, from, to, o.obstacle_margin, 1);
  const auto right = detail::LegPolyline(s, from, to, o.obstacle_margin, -1);
  ASSERT_EQ(plain.size(), 3u);
  ASSERT_EQ(right.size(), 3u);
  EXPECT_GT(plain[1].y(), s.obstacles[0].radius);
  EXPECT_EQ(left, plain);
  EXPECT_LT(right[1].y(), -s.obstacles[0].radius);
  EXPECT_EQ(detail::FirstLegSide(t, s, detail::StraightLegsGuess(t, s, o.obstacle_margin),
                                 o.obstacle_margin),
            1);
  for (const int side : {1, -1}) {
    const Eigen::VectorXd z =
        detail::StraightLegsGuess(t, s, o.obstacle_margin, false, nullptr, side);
    EXPECT_EQ(detail::FirstLegSide(t, s, z, o.obstacle_margin), side);
    double y_at_obstacle = 0.0, nearest = 1e9;
    for (int j = 0; j < t.nodes(); ++j) {
      const double dx =
          std::abs(z[detail::Transcription::Index(j, 0)] * detail::kMetresPerUnit - 1000e-6);
      if (dx < nearest) {
        nearest = dx;
        y_at_obstacle = z[detail::Transcription::Index(j, 1)] * detail::kMetresPerUnit;
      }
    }
    EXPECT_GT(side * y_at_obstacle, s.obstacles[0].radius) << side;
  }
  for (const char* name : {"wall.yaml", "turn90.yaml"}) {
    const model::Scenario w = Example(name);
    const detail::Transcription tw(w, o, 20);
    EXPECT_EQ(detail::FirstLegSide(tw, w, detail::StraightLegsGuess(tw, w, o.obstacle_margin),
                                   o.obstacle_margin),
              0)
        << name;
  }
}

// The wall example's grid way, pulled taut, against the shortest way from the geometry: the two
// tangents from start and goal to the top disc grown by the clearance, and the arc between them.
TEST(GuessPath, GoesThroughTheWallsGapNearlyAsShortAsTheTangents) {
  const model::Scenario s = Example("wall.yaml");
  const Eigen::Vector2d from(s.start.x, s.start.y), to = s.waypoints[0].position;
  constexpr double kClearance = 35e-6;
  EXPECT_FALSE(detail::SegmentClear(s, from, to, kClearance));
  const auto way = detail::GridPolyline(s, from, to, kClearance);
  ASSERT_TRUE(way.has_value());
  ASSERT_GE(way->size(), 3u);
  EXPECT_EQ(way->front(), from);
  EXPECT_EQ(way->back(), to);
  double length = 0.0;
  for (std::size_t i = 0; i + 1 < way->size(); ++i) {
    const Eigen::Vector2d a = (*way)[i], b = (*way)[i + 1];
    length += (b - a).norm();
    for (int k = 0; k <= 200; ++k) {  // every segment clear, by sampling
      const Eigen::Vector2d p = a + (b - a) * (k / 200.0);
      EXPECT_TRUE(s.chamber->Contains(p));
      for (const model::Obstacle& o : s.obstacles) {
        EXPECT_GE((p - o.centre).norm(), o.radius + kClearance * (1 - 1e-9));
      }
    }
  }
  // Symmetric about x = 1000 µm round the top disc (centre c, grown radius R).
  const model::Obstacle& top = s.obstacles.back();
  const double R = top.radius + kClearance, d = (top.centre - from).norm();
  const double tangent = std::sqrt(d * d - R * R);
  const double beta = std::atan2(top.centre.y() - from.y(), top.centre.x() - from.x());
  const double arc = std::numbers::pi + 2.0 * beta - 2.0 * std::acos(R / d);
  const double shortest = 2.0 * tangent + R * arc;
  // Tolerance: corners at grid points (20 µm cells) approximate the arc; a few per cent.
  constexpr double kGridRelTol = 0.03;
  EXPECT_GE(length, shortest * (1 - 1e-9));
  EXPECT_LE(length, shortest * (1 + kGridRelTol));
}

model::Scenario Enclosed() {
  // A waypoint in a ring of twelve discs (radius 120 µm on a 300 µm circle: they overlap).
  model::Scenario s = Example("obstacle.yaml");
  s.obstacles.clear();
  for (int a = 0; a < 12; ++a) {
    const double angle = a * std::numbers::pi / 6.0;
    s.obstacles.push_back(
        {Eigen::Vector2d(1000e-6 + 300e-6 * std::cos(angle), 300e-6 * std::sin(angle)), 120e-6});
  }
  model::Waypoint inside;
  inside.position = Eigen::Vector2d(1000e-6, 0.0);
  inside.radius = 20e-6;
  s.waypoints = {inside};
  return s;
}

// The separation proof: a closed ring and a wall that meets the chamber's walls are proved
// closed; the wall example's gap, a ring with one disc missing and a lone obstacle are not.
TEST(GuessPath, ProvesOnlyWhatIsClosed) {
  const model::Scenario ring = Enclosed();
  const Eigen::Vector2d start(ring.start.x, ring.start.y);
  EXPECT_TRUE(detail::ProvablySeparated(ring, start, ring.waypoints[0].position, 0.0));
  model::Scenario open_ring = ring;
  open_ring.obstacles.erase(open_ring.obstacles.begin() + 6);  // the disc facing the start
  EXPECT_FALSE(detail::ProvablySeparated(open_ring, start, ring.waypoints[0].position, 0.0));
  model::Scenario wall = Example("wall.yaml");
  EXPECT_FALSE(detail::ProvablySeparated(wall, start, wall.waypoints[0].position, 0.0));
  wall.obstacles.push_back({Eigen::Vector2d(1000e-6, 960e-6), 250e-6});  // up to the chamber
  wall.obstacles.push_back({Eigen::Vector2d(1000e-6, 1440e-6), 250e-6});
  EXPECT_TRUE(detail::ProvablySeparated(wall, start, wall.waypoints[0].position, 0.0));
  const model::Scenario one = Example("obstacle.yaml");
  EXPECT_FALSE(detail::ProvablySeparated(one, start, one.waypoints[0].position, 0.0));
}

// An enclosed waypoint is a clear status, not an iteration limit: infeasible, naming it.
TEST(CollocationSolver, EnclosedWaypointIsInfeasibleAndNamed) {
  const model::Scenario s = Enclosed();
  Options o;
  o.max_iterations = 50;  // the proof runs after Ipopt gives up
  const auto r = CollocationSolver(o).Solve(s);
  EXPECT_EQ(r.summary.termination, Termination::kInfeasible) << r.summary.message;
  EXPECT_NE(r.summary.message.find("waypoint 0 cannot be reached"), std::string::npos)
      << r.summary.message;
  EXPECT_FALSE(r.verification.passed);
}

// A waypoint behind the cell: the default guess turns on the tightest circle first instead of
// pointing the cell backwards (a jump of π in φ at the first node, where Ipopt spent 111
// iterations; 51 now).
TEST(CollocationSolver, GuessForAWaypointBehindStartsWithATurn) {
  const model::Scenario s = Example("uturn.yaml");
  const detail::Transcription t(s, Options{}, 20);
  const Eigen::VectorXd z = detail::StraightLegsGuess(t, s, Options{}.obstacle_margin);
  double largest_step = 0.0;
  for (int j = 0; j + 1 < t.nodes(); ++j) {
    largest_step = std::max(largest_step, std::abs(z[detail::Transcription::Index(j + 1, 2)] -
                                                   z[detail::Transcription::Index(j, 2)]));
  }
  EXPECT_LT(largest_step, 0.5);  // a turn of more than π spread over the arc's nodes
  // It arrives with the heading of the tangent from the turning circle to the waypoint, 800 µm
  // behind: a turn of π + atan(r / l) + atan(r / t), t the tangent's length.
  const double r = model::TightestLeftTurn(s.cell, s.field.max_magnitude).radius;
  const double l = 800e-6, t_len = l;  // |centre − waypoint|² − r² = l² + r² − r²
  const double turn = std::numbers::pi + std::atan2(r, l) + std::atan2(r, t_len);
  EXPECT_NEAR(std::abs(z[detail::Transcription::Index(t.nodes() - 1, 2)]), turn, 1e-9);
}

// The straight legs' field sits inside its bounds by more than Ipopt's bound push (κ₁ = κ₂ =
// 1e-2: the slack of |E|² ≤ E_max² starts ≥ 0.2475 (V/cm)² inside at 5 V/cm), so the guess starts
// primal feasible there (at E_max it started 0.245 off, the channel's inf_pr at iteration 0), and
// the segments are timed at the aligned speed of the field they carry.
void ExpectStraightLegFieldInsideBoundsAndTimed(const model::Scenario& s) {
  const detail::Transcription t(s, Options{}, 20);
  const Eigen::VectorXd z = detail::StraightLegsGuess(t, s, Options{}.obstacle_margin);
  const double e_max = s.field.max_magnitude / detail::kVoltsPerMetrePerUnit;
  const double e_min = s.field.min_magnitude / detail::kVoltsPerMetrePerUnit;
  constexpr double kBoundPush = 1e-2;  // Ipopt's bound_push and bound_frac defaults
  const double push = kBoundPush * std::max(1.0, e_max * e_max);
  double magnitude = 0.0;
  for (int j = 0; j < t.nodes(); ++j) {
    const double e2 = std::pow(z[detail::Transcription::Index(j, 3)], 2) +
                      std::pow(z[detail::Transcription::Index(j, 4)], 2);
    EXPECT_LT(e2, e_max * e_max - push) << "node " << j;
    EXPECT_GT(e2, e_min * e_min + push) << "node " << j;
    magnitude = std::sqrt(e2);
  }
  // The whole leg at one speed: duration × the aligned terminal speed at |E| = the distance.
  constexpr double kTimingTol = 1e-12;  // the same division, a few roundings
  const double speed = model::TerminalSpeed(s.cell, 0.0, magnitude * detail::kVoltsPerMetrePerUnit);
  EXPECT_NEAR(z[t.DurationIndex(0)] * speed / 1000e-6, 1.0, kTimingTol);
}

TEST(CollocationSolver, StraightLegsFieldIsInsideItsBoundsAndTimesTheLegs) {
  model::Scenario s = Example("straight.yaml");  // one leg, 1 mm straight ahead
  ExpectStraightLegFieldInsideBoundsAndTimed(s);
  // A narrow band of magnitudes, E_min above 0.8 E_max: the guess stays inside it.
  s.field.min_magnitude = 0.9 * s.field.max_magnitude;
  ExpectStraightLegFieldInsideBoundsAndTimed(s);
}

// The first leg turns first from 60° off the start heading (the start's heading is fixed; a
// straight guess would turn it in one jump at the pinned node); later legs only from 135°.
TEST(CollocationSolver, GuessForAFirstWaypointFarOffTheHeadingStartsWithATurn) {
  model::Scenario s = Example("zigzag5.yaml");  // start at the origin heading +x
  const double d = 700e-6, first_bearing = 100.0 * std::numbers::pi / 180.0;
  const Eigen::Vector2d w0 = d * Eigen::Vector2d(std::cos(first_bearing), std::sin(first_bearing));
  // The turn leaves the left circle (centre c = (0, r)) on the tangent to w0: with v = w0 − c
  // and t = √(|v|² − r²), v is (t, −r) in the frame of the arrival heading θ, so θ = ∠v +
  // atan(r/t).
  const double r = model::TightestLeftTurn(s.cell, s.field.max_magnitude).radius;
  const Eigen::Vector2d v = w0 - Eigen::Vector2d(0.0, r);
  const double arrival =
      std::atan2(v.y(), v.x()) + std::atan2(r, std::sqrt(v.squaredNorm() - r * r));
  // The second waypoint 800 µm on, 100° to the left of the arrival heading.
  const double second = arrival + 100.0 * std::numbers::pi / 180.0;
  s.waypoints.resize(2);
  s.waypoints[0].position = w0;
  s.waypoints[1].position = w0 + 800e-6 * Eigen::Vector2d(std::cos(second), std::sin(second));
  for (auto& w : s.waypoints)
    w.heading.reset();
  const detail::Transcription t(s, Options{}, 20);
  const Eigen::VectorXd z = detail::StraightLegsGuess(t, s, Options{}.obstacle_margin);
  auto heading = [&](int node) { return z[detail::Transcription::Index(node, 2)]; };
  // Node end0 is shared with the second leg, whose guess starts there.
  const int end0 = t.LegEndNode(0);
  for (int j = 0; j + 1 < end0; ++j)
    EXPECT_LT(std::abs(heading(j + 1) - heading(j)), 0.5) << "node " << j;
  EXPECT_NEAR(heading(end0 - 1), arrival, 1e-9);
  // The second leg, as far off its arrival heading, is guessed straight along its line from its
  // first node on.
  EXPECT_NEAR(heading(end0), second, 1e-9);
  EXPECT_NEAR(heading(t.LegEndNode(1) - 1), second, 1e-9);
}

// A waypoint 500 µm away, 70° to the right, lies inside the tightest right turning circle
// (centre 290 µm to the right of the start: 249 µm from the waypoint), so no right turn reaches
// it. Straight at it, Ipopt stopped at its iteration limit, and the fallback guess round the
// other side (a left loop) then solved it in 66 more iterations on a 1.595 s optimum. The first
// leg's guess now turns away (left) and then right onto it: one solve, 69 iterations, 0.954 s
// (64 with the straight segments at E_max).
model::Scenario InsideTheRightTurningCircle() {
  model::Scenario s = Example("zigzag5.yaml");
  s.waypoints.resize(1);
  s.waypoints[0].position = Eigen::Vector2d(170e-6, -472e-6);
  s.waypoints[0].heading.reset();
  return s;
}

TEST(CollocationSolver, GuessTurnsAwayFromAFirstWaypointInsideTheTurningCircle) {
  const model::Scenario s = InsideTheRightTurningCircle();
  const detail::Transcription t(s, Options{}, 20);
  const Eigen::VectorXd z = detail::StraightLegsGuess(t, s, Options{}.obstacle_margin);
  auto heading = [&](int node) { return z[detail::Transcription::Index(node, 2)]; };
  const int last = t.nodes() - 1;
  double highest = heading(0);
  for (int j = 0; j < last; ++j) {
    EXPECT_LT(std::abs(heading(j + 1) - heading(j)), 0.5) << "node " << j;
    highest = std::max(highest, heading(j + 1));
  }
  EXPECT_GT(heading(1), 0.0);               // away: left
  EXPECT_GT(highest - heading(last), 0.5);  // then back to the right
  EXPECT_NEAR(z[detail::Transcription::Index(last, 0)], 170e-6 / detail::kMetresPerUnit, 1e-9);
  EXPECT_NEAR(z[detail::Transcription::Index(last, 1)], -472e-6 / detail::kMetresPerUnit, 1e-9);
}

TEST(CollocationSolver, FallbackGuessGoesRoundAWaypointInsideTheTurningCircle) {
  const model::Scenario s = InsideTheRightTurningCircle();
  const detail::Transcription t(s, Options{}, 20);
  int rounded = -1;
  (void)detail::StraightLegsGuess(t, s, Options{}.obstacle_margin, false, &rounded);
  EXPECT_EQ(rounded, 0);
  const Eigen::VectorXd round =
      detail::StraightLegsGuess(t, s, Options{}.obstacle_margin, true, &rounded);
  EXPECT_EQ(rounded, 1);
  // The fallback turns left only, the long way round (more than π), and never back.
  for (int j = 0; j + 1 < t.nodes(); ++j) {
    EXPECT_GE(round[detail::Transcription::Index(j + 1, 2)],
              round[detail::Transcription::Index(j, 2)] - 1e-12)
        << "node " << j;
  }
  EXPECT_GT(round[detail::Transcription::Index(t.nodes() - 1, 2)], std::numbers::pi);
  // Waypoints outside their turning circles (every example) get no fallback.
  for (const char* name : {"straight.yaml", "turn90.yaml", "uturn.yaml", "zigzag5.yaml"}) {
    const model::Scenario e = Example(name);
    const detail::Transcription te(e, Options{}, 20);
    (void)detail::StraightLegsGuess(te, e, Options{}.obstacle_margin, true, &rounded);
    EXPECT_EQ(rounded, 0) << name;
  }
}

TEST(CollocationSolver, ReachesAWaypointInsideTheTurningCircle) {
  const model::Scenario s = InsideTheRightTurningCircle();
  const auto r = CollocationSolver().Solve(s);
  ExpectVerifiedWithinLimits(s, r);
  // From the turning-away guess, without the fallback's second solve.
  EXPECT_EQ(r.summary.solves, 1);
  EXPECT_EQ(r.summary.message.find("far side"), std::string::npos) << r.summary.message;
}

// Between two nodes the path bulges from the chord by up to L²/(8 R_min) (9.7 µm for the
// obstacle example's 150 µm intervals at N = 20, against a 5 µm margin); the midpoint constraint
// allows for it. With the bare chord midpoint the first solve's path entered the obstacle by
// 1.2 µm on the full model.
TEST(CollocationSolver, PathBetweenNodesClearsTheObstacle) {
  const model::Scenario s = Example("obstacle.yaml");
  Options o;
  o.max_refinements = 0;
  const auto r = CollocationSolver(o).Solve(s);
  ASSERT_FALSE(r.verification.trajectory.states.empty());
  const model::Obstacle& ob = s.obstacles[0];
  double closest = std::numeric_limits<double>::infinity();
  for (const auto& x : r.verification.trajectory.states) {
    closest = std::min(closest, (x.head<2>() - ob.centre).norm());
  }
  EXPECT_GT(closest, ob.radius);
}

// The local error estimate: ~0 on nodes taken from an accurate simulation, and a node moved by
// δ shows up as δ in the two intervals that touch it and nowhere else.
TEST(MeshRefinement, IntervalErrorsLocateAnInconsistentNode) {
  // Without and with a planned sway (the estimate then runs on the swaying model).
  for (bool swaying : {false, true}) {
    model::Scenario s = Example("uturn.yaml");
    if (swaying) {
      s.planned_sway = model::SwayParameters{};
      s.planned_sway->phase = 0.4;
    }
    const model::SwayPath sway = model::PlannedSwayPath(s, 0.0, 0.0);
    const Options o;
    const detail::Transcription t20(s, o, 20);
    // Exact nodes: integrate accurately under a rotating field and sample at the nodes.
    Eigen::VectorXd z = Eigen::VectorXd::Zero(t20.num_variables());
    z[t20.DurationIndex(0)] = 1.0;
    const model::OverdampedDynamics dyn(s.cell, o.kink_smoothing);
    model::OverdampedDynamics::State x(0, 0, 0);
    const model::OverdampedStepper stepper(dyn);
    auto field_at = [](double t) {
      return model::FieldVector(500.0 * std::cos(2.0 * t + 1.0), 500.0 * std::sin(2.0 * t + 1.0));
    };
    // The swaying reference: classical RK4 at 0.5 ms (local error ~ h⁵, ≪ 1 nm per step).
    auto rates = [&](double t, const model::OverdampedDynamics::State& y) {
      return dyn.Rates(y[2] + sway.SpiralAngle(t), field_at(t));
    };
    for (int j = 0; j < t20.nodes(); ++j) {
      const double tj = j / 20.0;
      if (j > 0) {
        for (int k = 0; k < 100; ++k) {  // 0.5 ms steps: far below the estimate's own 5 ms
          const double a = tj - 0.05 + k * 5e-4, h = 5e-4;
          if (!swaying) {
            x = stepper.Step(x, field_at(a), field_at(a + h), h);
            continue;
          }
          const auto k1 = rates(a, x);
          const auto k2 = rates(a + h / 2, x + h / 2 * k1);
          const auto k3 = rates(a + h / 2, x + h / 2 * k2);
          const auto k4 = rates(a + h, x + h * k3);
          x += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
        }
      }
      z[detail::Transcription::Index(j, 0)] = x[0] / detail::kMetresPerUnit;
      z[detail::Transcription::Index(j, 1)] = x[1] / detail::kMetresPerUnit;
      z[detail::Transcription::Index(j, 2)] = x[2];
      z[detail::Transcription::Index(j, 3)] = field_at(tj).x() / detail::kVoltsPerMetrePerUnit;
      z[detail::Transcription::Index(j, 4)] = field_at(tj).y() / detail::kVoltsPerMetrePerUnit;
    }
    t20.FillNodeTimes(z);
    // The reference used a rotating field; the estimate a linear one between nodes: their gap
    // is the chord's, |E| lower by 1 − cos(0.05) ≈ 1.2e-3 over 50 ms — well under 0.1 µm.
    for (double e : detail::IntervalErrors(t20, z, s, o.kink_smoothing))
      EXPECT_LT(e, 0.1e-6) << swaying;
    constexpr double kShift = 3e-6;  // m
    z[detail::Transcription::Index(7, 1)] += kShift / detail::kMetresPerUnit;
    const std::vector<double> e = detail::IntervalErrors(t20, z, s, o.kink_smoothing);
    for (int i = 0; i < 20; ++i) {
      if (i == 6) {
        EXPECT_NEAR(e[6], kShift, 0.1e-6);  // its end moved
      } else if (i == 7) {
        EXPECT_NEAR(e[7], kShift, 0.1e-6);  // its start moved (f does not depend on X, Y)
      } else {
        EXPECT_LT(e[static_cast<std::size_t>(i)], 0.1e-6) << i << " " << swaying;
      }
    }
  }
}

TEST(MeshRefinement, HalvesTheIntervalsAboveTheTolerance) {
  const model::Scenario s = Example("zigzag5.yaml");
  const detail::Transcription t(s, Options{}, 4);  // 5 legs of 4
  std::vector<double> errors(20, 1e-9);
  errors[1] = errors[13] = 1e-6;
  int split = 0;
  const auto f = detail::RefinedFractions(t, errors, 1e-7, &split);
  EXPECT_EQ(split, 2);
  ASSERT_EQ(f.size(), 5u);
  EXPECT_EQ(f[0], (std::vector<double>{0.25, 0.125, 0.125, 0.25, 0.25}));
  EXPECT_EQ(f[3], (std::vector<double>{0.25, 0.125, 0.125, 0.25, 0.25}));
  EXPECT_EQ(f[1], (std::vector<double>{0.25, 0.25, 0.25, 0.25}));
  // None above the tolerance: everything halves (the failure lies elsewhere).
  const auto all = detail::RefinedFractions(t, std::vector<double>(20, 1e-9), 1e-7, &split);
  EXPECT_EQ(split, 20);
  EXPECT_EQ(all[2], std::vector<double>(8, 0.125));
  // Interpolation onto the refined mesh keeps a path that is linear in time exactly.
  const detail::Transcription fine(s, Options{}, f);
  Eigen::VectorXd z(t.num_variables());
  for (int k = 0; k < 5; ++k)
    z[t.DurationIndex(k)] = 1.0 + k;
  for (int j = 0; j < t.nodes(); ++j) {
    for (int c = 0; c < 5; ++c)
      z[detail::Transcription::Index(j, c)] = 2.0 * t.NodeTime(z, j) + c;
  }
  const Eigen::VectorXd out = detail::Refine(t, z, fine);
  for (int j = 0; j < fine.nodes(); ++j) {
    for (int c = 0; c < 5; ++c) {
      EXPECT_NEAR(out[detail::Transcription::Index(j, c)], 2.0 * fine.NodeTime(out, j) + c, 1e-12);
    }
  }
}

// From a first mesh too coarse for the full model (4 intervals per leg of the zigzag, about
// 0.25 s each; 10 on the obstacle example used to fail verification, but since the monotone
// barrier its first solve lands on an optimum that verifies) refinement reaches a verified
// schedule, never on more intervals than doubling would give (20 · 2^(solves − 1)); that it
// halves only where the error is, is HalvesTheIntervalsAboveTheTolerance's.
TEST(MeshRefinement, RefinesACoarseFirstMeshLocally) {
  const model::Scenario s = Example("zigzag5.yaml");
  Options o;
  o.intervals_per_leg = 4;
  // From the straight legs 4 intervals per leg fail verification; from the steered guess the
  // first mesh verifies at once, which tests nothing here.
  o.initial_guess = Options::InitialGuess::kStraightLegs;
  const auto r = CollocationSolver(o).Solve(s);
  ExpectVerifiedWithinLimits(s, r);
  ASSERT_GE(r.summary.solves, 2);
  EXPECT_GT(r.summary.intervals, 20);
  EXPECT_LE(r.summary.intervals, 20 << (r.summary.solves - 1));
}

// After a turn the guess's heading is unwrapped (220° after the U-turn's arc): the next leg's
// direction is taken on the nearest branch, not atan2's (which would jump by almost 2π).
TEST(CollocationSolver, GuessHeadingsDoNotJumpByTurns) {
  model::Scenario s = Example("uturn.yaml");
  model::Waypoint next;
  next.position = Eigen::Vector2d(-1600e-6, -200e-6);
  next.radius = 30e-6;
  s.waypoints.push_back(next);
  const detail::Transcription t(s, Options{}, 20);
  const Eigen::VectorXd z = detail::StraightLegsGuess(t, s, Options{}.obstacle_margin);
  for (int j = 0; j + 1 < t.nodes(); ++j) {
    EXPECT_LE(
        std::abs(z[detail::Transcription::Index(j + 1, 2)] - z[detail::Transcription::Index(j, 2)]),
        std::numbers::pi)
        << "node " << j;
  }
}

TEST(CollocationSolver, PassesIpoptOptionsThroughAndRejectsUnknownOnes) {
  const model::Scenario s = Example("straight.yaml");
  Options o;
  // One guess: a failed solve from the steered guess is repeated from the straight legs.
  o.initial_guess = Options::InitialGuess::kStraightLegs;
  o.ipopt_options = {{"max_iter", "3"}};
  const auto r = CollocationSolver(o).Solve(s);
  EXPECT_EQ(r.summary.termination, Termination::kIterationLimit);
  EXPECT_EQ(r.summary.iterations, 3);
  o.ipopt_options = {{"mu_strategy", "monotone"}, {"mu_init", "1e-2"}};
  // Typed setters only: trying the string setter on a number made Ipopt print a complaint.
  ::testing::internal::CaptureStdout();
  EXPECT_TRUE(CollocationSolver(o).Solve(s).summary.IsSuccess());
  EXPECT_EQ(::testing::internal::GetCapturedStdout(), "");
  o.ipopt_options = {{"max_iter", "2.5"}};
  EXPECT_THROW((void)CollocationSolver(o).Solve(s), std::invalid_argument);
  o.ipopt_options = {{"no_such_option", "1"}};
  EXPECT_THROW((void)CollocationSolver(o).Solve(s), std::invalid_argument);
  o.ipopt_options = {{"max_iter", "many"}};
  EXPECT_THROW((void)CollocationSolver(o).Solve(s), std::invalid_argument);
}

TEST(CollocationSolver, IgnoresAnIpoptOptFileInTheWorkingDirectory) {
  // Ipopt reads ./ipopt.opt by default; a stray one must not change the solver.
  const std::filesystem::path previous = std::filesystem::current_path();
  const std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                    ("galvaplan_ipopt_opt_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  { std::ofstream(dir / "ipopt.opt") << "max_iter 1\n"; }
  std::filesystem::current_path(dir);
  const model::Scenario s = Example("straight.yaml");
  const auto r = CollocationSolver().Solve(s);
  std::filesystem::current_path(previous);
  std::filesystem::remove_all(dir);
  EXPECT_TRUE(r.summary.IsSuccess()) << r.summary.message;
  EXPECT_GT(r.summary.iterations, 1);
}

TEST(CollocationSolver, HeadingWindowAtAWaypointIsMet) {
  model::Scenario s = Example("turn90.yaml");
  s.waypoints[0].heading = std::numbers::pi / 2;  // arrive heading +Y
  s.waypoints[0].heading_tolerance = 15.0 * std::numbers::pi / 180;
  const auto r = CollocationSolver().Solve(s);
  ExpectVerifiedWithinLimits(s, r);
  EXPECT_NEAR(r.verification.waypoints[0].heading, std::numbers::pi / 2,
              s.waypoints[0].heading_tolerance);
}

TEST(CollocationSolver, UnreachableWaypointEndsWithAClearFailure) {
  model::Scenario s = Example("straight.yaml");
  s.waypoints[0].position = {5000e-6, 0};
  s.max_duration = 1.0;  // 5 mm in 1 s: faster than any cell swims
  const auto r = CollocationSolver().Solve(s);
  EXPECT_FALSE(r.summary.IsSuccess());
  EXPECT_NE(r.summary.termination, Termination::kSuccess);
  EXPECT_FALSE(r.summary.message.empty());
  EXPECT_FALSE(r.verification.passed);
}

// Without a time bound min_energy is still bounded: |E| ≥ E_min gives ∫|E|² ≥ E_min² T, and
// going slower than v0 is not possible. The optimum lies between that bound and the energy of
// the minimum-time plan (a feasible schedule of the same problem).
TEST(CollocationSolver, MinEnergyWithoutATimeBoundIsBounded) {
  model::Scenario s = Example("straight.yaml");
  s.max_duration.reset();
  const auto fastest = CollocationSolver().Solve(s);
  ASSERT_TRUE(fastest.summary.IsSuccess());
  double fastest_energy = 0.0;  // (V/cm)² s, trapezoidal over the schedule's rows
  const auto& rows = fastest.schedule.rows();
  for (std::size_t i = 1; i < rows.size(); ++i) {
    const double a = rows[i - 1].field.squaredNorm(), b = rows[i].field.squaredNorm();
    fastest_energy += 0.5 * (a + b) * (rows[i].time - rows[i - 1].time) * 1e-4;
  }
  s.objective = model::Objective::kMinEnergy;
  const auto r = CollocationSolver().Solve(s);
  ExpectVerifiedWithinLimits(s, r);
  const double e_min = s.field.min_magnitude * 1e-2;  // V/cm
  EXPECT_GE(r.summary.objective, e_min * e_min * r.summary.duration * (1.0 - 1e-6));
  EXPECT_LT(r.summary.objective, fastest_energy);
}

TEST(CollocationSolver, MinEnergyUsesWeakFieldsWhenTimeAllows) {
  model::Scenario s = Example("straight.yaml");
  s.objective = model::Objective::kMinEnergy;
  s.max_duration = 4.0;
  const auto r = CollocationSolver().Solve(s);
  ExpectVerifiedWithinLimits(s, r);
  EXPECT_LT(r.verification.max_field, 0.9 * s.field.max_magnitude);  // no need for E_max
}

TEST(CollocationSolver, WarmStartFromASolvedScheduleConvergesFaster) {
  const model::Scenario s = Example("turn90.yaml");
  const auto cold = CollocationSolver().Solve(s);
  ASSERT_TRUE(cold.summary.IsSuccess());
  const auto warm = CollocationSolver().Solve(s, &cold.schedule);
  ExpectVerifiedWithinLimits(s, warm);
  EXPECT_LT(warm.summary.iterations, cold.summary.iterations);
  EXPECT_NEAR(warm.summary.duration, cold.summary.duration, 0.02 * cold.summary.duration);
}

TEST(CollocationSolver, OptionsAreValidated) {
  Options o;
  o.intervals_per_leg = 1;
  EXPECT_THROW(CollocationSolver{o}, std::invalid_argument);
  o = {};
  o.waypoint_margin = 1.5;
  EXPECT_NE(o.ValidationError().find("waypoint_margin"), std::string::npos);
}

}  // namespace
}  // namespace galvaplan::optimal_control
