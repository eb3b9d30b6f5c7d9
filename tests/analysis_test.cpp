#include "galvaplan/model/analysis.hpp"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <numbers>

#include "galvaplan/model/integrators.hpp"
#include "test_support.hpp"

namespace galvaplan::model {
namespace {

using galvaplan::testing::kFiniteDifferenceRelTol;
using galvaplan::testing::kFiniteDifferenceStep;
using galvaplan::testing::TestFields;
using galvaplan::testing::ValidShapes;
constexpr double kPi = std::numbers::pi;

TEST(Linearization, NumericalTorqueSlopeAtAlignmentEqualsQ) {
  for (const CellParameters& p : ValidShapes()) {
    const LudloffForces forces(p);
    for (double field : TestFields()) {
      const double h = kFiniteDifferenceStep;
      const double numeric = (forces.Torque(h, field) - forces.Torque(-h, field)) / (2 * h);
      const double q = TorqueSlopeAtAlignment(p, field);
      EXPECT_NEAR(numeric, q, kFiniteDifferenceRelTol * std::abs(q));
      const double analytic = forces.EvaluateWithDerivatives(1.0, 0.0, field).dtorque_dangle;
      EXPECT_NEAR(analytic, q, 1e-13 * std::abs(q));
      EXPECT_LT(q, 0.0);
    }
  }
}

TEST(Linearization, BothEigenvaluesHaveNegativeRealPart) {
  for (const CellParameters& p : ValidShapes()) {
    for (double field : TestFields()) {
      const AlignmentLinearization lin = LinearizeAtAlignment(p, field);
      EXPECT_LT(lin.eigenvalue1.real(), 0.0);
      EXPECT_LT(lin.eigenvalue2.real(), 0.0);
      // Viète (Sec. 3.3): λ1 + λ2 = −D'/I, λ1 λ2 = −Q/I.
      const double I = p.MomentOfInertia(), Dr = p.RotationalDrag();
      EXPECT_NEAR((lin.eigenvalue1 + lin.eigenvalue2).real(), -Dr / I, 1e-12 * Dr / I);
      EXPECT_NEAR((lin.eigenvalue1 * lin.eigenvalue2).real(), -lin.torque_slope / I,
                  1e-9 * std::abs(lin.torque_slope / I));
      // And they are the eigenvalues of Ã computed independently.
      Eigen::EigenSolver<Eigen::Matrix2d> solver(lin.system_matrix);
      const auto ev = solver.eigenvalues();
      const double e1 =
          std::min(std::abs(ev[0] - lin.eigenvalue1), std::abs(ev[1] - lin.eigenvalue1));
      EXPECT_LE(e1, 1e-9 * std::abs(lin.eigenvalue1));
    }
  }
  EXPECT_THROW(LinearizeAtAlignment(CellParameters{}, 0.0), std::invalid_argument);
}

TEST(Potential, HasItsOnlyMinimumAtAlignment) {
  for (const CellParameters& p : ValidShapes()) {
    for (double field : TestFields()) {
      const auto profile = ForceProfile(p, field, 721);
      const std::size_t zero = 360;
      ASSERT_EQ(profile[zero].relative_angle, 0.0);
      EXPECT_EQ(profile[zero].potential, 0.0);
      // U strictly increases away from 0 on both sides: no other local minimum.
      for (std::size_t i = zero + 1; i < profile.size(); ++i) {
        EXPECT_GT(profile[i].potential, profile[i - 1].potential) << profile[i].relative_angle;
      }
      for (std::size_t i = zero; i-- > 0;) {
        EXPECT_GT(profile[i].potential, profile[i + 1].potential) << profile[i].relative_angle;
      }
    }
  }
}

TEST(Potential, IsMinusTheIntegralOfTheTorque) {
  const CellParameters p;
  const LudloffForces forces(p);
  // −dU/dφ = τ by central differences.
  for (double phi : {-2.5, -1.0, 0.3, 1.37, 2.9}) {
    const double h = kFiniteDifferenceStep;
    const double dU = (RotationalPotential(forces, phi + h, 500.0) -
                       RotationalPotential(forces, phi - h, 500.0)) /
                      (2 * h);
    EXPECT_NEAR(-dU, forces.Torque(phi, 500.0), kFiniteDifferenceRelTol * 2e-14);
  }
  // U(π) against a much finer composite Simpson rule (error ~ (π/2e5)^4 relative).
  const int n = 200000;
  const double h = kPi / n;
  double sum = forces.Torque(0, 500.0) + forces.Torque(kPi, 500.0);
  for (int i = 1; i < n; ++i)
    sum += (i % 2 ? 4.0 : 2.0) * forces.Torque(i * h, 500.0);
  const double simpson = -sum * h / 3.0;
  EXPECT_NEAR(RotationalPotential(forces, kPi, 500.0), simpson, 1e-12 * std::abs(simpson));
}

TEST(TerminalSpeed, MatchesThePaperAndHandDerivations) {
  const CellParameters p;
  // Eq. 11–12: the regular speed is ~400 µm/s (f0n rounded to 4.71e-6: 0.1 %).
  EXPECT_NEAR(TerminalSpeed(p, 0.0, 0.0), 400e-6, 0.4e-6);
  // Aligned at 5 V/cm: 1 + βE = 2, so twice the regular speed (docs/architecture.md: 800 µm/s).
  EXPECT_NEAR(TerminalSpeed(p, 0.0, 500.0), 2.0 * p.RegularSpeed(), 1e-15);
  // φ = 90°: |w| = 2L√(R² − l²)/R = 60 µm, so F = n f (2L − |w|) = 2 f0n · 40 µm at
  // 5 V/cm, four times the regular F = 2 f0n · 10 µm.
  EXPECT_NEAR(TerminalSpeed(p, kPi / 2, 500.0), 4.0 * p.RegularSpeed(), 1e-15);
  // Issue 7 (an independent implementation): ~1650 µm/s at ±75° (1 %).
  EXPECT_NEAR(TerminalSpeed(p, 75.0 * kPi / 180, 500.0), 1650e-6, 16.5e-6);
  EXPECT_NEAR(TerminalSpeed(p, -75.0 * kPi / 180, 500.0), 1650e-6, 16.5e-6);
}

// The tightest turn, checked by simulation: a field that keeps the turn's angle from the heading
// (rotating at the turn rate) drives the overdamped cell round a circle of the turn's radius, back
// to its start after 2π / φ̇. The mirror-image field turns it right at the same rate.
TEST(TightestLeftTurn, IsTheCircleASimulatedCellSwims) {
  const CellParameters p;
  for (double field : {100.0, 500.0}) {
    const TightestTurn turn = TightestLeftTurn(p, field);
    ASSERT_TRUE(std::isfinite(turn.radius));
    EXPECT_GT(turn.turn_rate, 0.0);
    EXPECT_NEAR(turn.radius, turn.speed / turn.turn_rate, 1e-15);
    const OverdampedDynamics dyn(p);
    const auto mirror = dyn.Rates(
        0.0, field * FieldVector(std::cos(turn.field_angle), -std::sin(turn.field_angle)));
    EXPECT_NEAR(mirror[2], -turn.turn_rate, 1e-12 * turn.turn_rate);
    const double period = 2.0 * kPi / turn.turn_rate;
    std::vector<FieldSchedule::Row> rows;
    constexpr int kRows = 4000;  // the chords' dip in |E|: 1 − cos(π/4000) ≈ 3e-7
    for (int i = 0; i <= kRows; ++i) {
      const double t = period * i / kRows;
      const double psi = turn.field_angle + turn.turn_rate * t;
      rows.push_back({t, field * FieldVector(std::cos(psi), std::sin(psi))});
    }
    SimulationOptions so;
    so.duration = period;
    so.output_interval = period / 400;
    const auto r = AdaptiveIntegrator(dyn).Simulate({0, 0, 0}, FieldSchedule(rows), so);
    double widest = 0.0;
    for (const auto& x : r.states)
      widest = std::max(widest, x.head<2>().norm());
    // Tolerance: the sampled circle's widest point misses the true diameter by at most
    // 1 − cos(π/400) ≈ 3e-5 of it; the integrator's error is far smaller.
    constexpr double kSamplingRelTol = 1e-4;
    EXPECT_NEAR(widest, 2.0 * turn.radius, kSamplingRelTol * 2.0 * turn.radius) << field;
    EXPECT_LT(r.states.back().head<2>().norm(), kSamplingRelTol * turn.radius) << field;
    EXPECT_NEAR(r.states.back()[2], 2.0 * kPi, 1e-4) << field;
  }
  EXPECT_THROW(TightestLeftTurn(p, 0.0), std::invalid_argument);
}

// Turn-then-straight lengths from the geometry: dead ahead (no turn, not a full circle — the
// rounding of −0 once made it one), a quarter and a half circle, a point behind, and a point
// inside the turning circle.
TEST(TurnThenStraight, MatchesTheGeometry) {
  const double r = 290e-6;
  double angle = -1.0;
  EXPECT_NEAR(TurnThenStraight(1e-3, 0.0, r, &angle), 1e-3, 1e-18);
  EXPECT_EQ(angle, 0.0);
  EXPECT_NEAR(TurnThenStraight(r, r, r, &angle), 0.5 * kPi * r, 1e-15);
  EXPECT_NEAR(angle, 0.5 * kPi, 1e-12);
  EXPECT_NEAR(TurnThenStraight(0.0, 2.0 * r, r, &angle), kPi * r, 1e-15);
  EXPECT_NEAR(angle, kPi, 1e-12);
  // Behind at (−L, 0): turn until the tangent from the circle reaches the point.
  const double l = 1e-3, dc = std::hypot(l, r), t = std::sqrt(dc * dc - r * r);
  const double alpha = kPi + std::atan2(r, l) + std::atan2(r, t);
  EXPECT_NEAR(TurnThenStraight(-l, 0.0, r, &angle), r * alpha + t, 1e-15);
  EXPECT_NEAR(angle, alpha, 1e-12);
  EXPECT_TRUE(std::isinf(TurnThenStraight(0.0, r, r, &angle)));
}

// The away-then-toward arcs, checked by driving a unit-speed unicycle along them (curvature −1/r
// for r·away, then +1/r for r·toward) with midpoint steps: it must end on the point, and a
// slightly smaller first arc must leave the point strictly inside the second circle (so the
// first arc is the least one). A midpoint step of ds on a circle falls short of the chord by
// ds³/(24 r²), so the drive errs by ≤ L (ds/r)²/24: with each arc (≤ 2πr) in 10,000 steps,
// ds/r ≤ 6.3e-4 and the error ≤ 2.1e-7 r (measured ≤ 1.1e-8 r); kDriveTol = 1e-6 r.
TEST(AwayThenToward, DrivesOntoThePointWithTheLeastFirstArc) {
  const double r = 290e-6, kDriveTol = 1e-6 * r;
  const std::vector<Eigen::Vector2d> inside = {{0.5 * r, 0.3 * r},   {0.1 * r, 1.9 * r},
                                               {-0.6 * r, 0.9 * r},  {0.9 * r, 1.2 * r},
                                               {1e-3 * r, 0.05 * r}, {0.0, 1.0 * r}};
  for (const Eigen::Vector2d& w : inside) {
    double away = -1.0, toward = -1.0;
    const double length = AwayThenToward(w.x(), w.y(), r, &away, &toward);
    ASSERT_TRUE(std::isfinite(length)) << w.transpose();
    EXPECT_GT(away, 0.0);
    EXPECT_GE(toward, 0.0);
    EXPECT_LT(toward, 2.0 * kPi);
    EXPECT_NEAR(length, r * (away + toward), 1e-15);
    double x = 0.0, y = 0.0, h = 0.0;
    for (const auto& [arc, curvature] : {std::pair{away, -1.0 / r}, std::pair{toward, 1.0 / r}}) {
      const int steps = 10000;
      const double ds = r * arc / steps;
      for (int i = 0; i < steps; ++i) {
        const double mid = h + 0.5 * curvature * ds;
        x += ds * std::cos(mid);
        y += ds * std::sin(mid);
        h += curvature * ds;
      }
    }
    EXPECT_NEAR(x, w.x(), kDriveTol) << w.transpose();
    EXPECT_NEAR(y, w.y(), kDriveTol) << w.transpose();
    // A first arc 1e-4 rad shorter: the left circle through its end still holds the point.
    const double a = away - 1e-4;
    const Eigen::Vector2d centre(2.0 * r * std::sin(a), 2.0 * r * std::cos(a) - r);
    EXPECT_LT((w - centre).norm(), r) << w.transpose();
  }
  double away = 0.0, toward = 0.0;
  for (const Eigen::Vector2d& w : {Eigen::Vector2d(r, r), Eigen::Vector2d(0.5 * r, -0.3 * r),
                                   Eigen::Vector2d(0.0, 0.0), Eigen::Vector2d(3.0 * r, r)}) {
    EXPECT_TRUE(std::isinf(AwayThenToward(w.x(), w.y(), r, &away, &toward))) << w.transpose();
  }
}

}  // namespace
}  // namespace galvaplan::model
