#include "galvaplan/model/analysis.hpp"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <numbers>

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
  // Aligned at 5 V/cm: 1 + βE = 2, so twice the regular speed (design.md: 800 µm/s).
  EXPECT_NEAR(TerminalSpeed(p, 0.0, 500.0), 2.0 * p.RegularSpeed(), 1e-15);
  // φ = 90°: |w| = 2L√(R² − l²)/R = 60 µm, so F = n f (2L − |w|) = 2 f0n · 40 µm at
  // 5 V/cm, four times the regular F = 2 f0n · 10 µm.
  EXPECT_NEAR(TerminalSpeed(p, kPi / 2, 500.0), 4.0 * p.RegularSpeed(), 1e-15);
  // Issue 7 (an independent implementation): ~1650 µm/s at ±75° (1 %).
  EXPECT_NEAR(TerminalSpeed(p, 75.0 * kPi / 180, 500.0), 1650e-6, 16.5e-6);
  EXPECT_NEAR(TerminalSpeed(p, -75.0 * kPi / 180, 500.0), 1650e-6, 16.5e-6);
}

}  // namespace
}  // namespace galvaplan::model
