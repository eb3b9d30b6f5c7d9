// The closed-form torque and propulsion against the geometric construction of Sec. 2.3.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "galvaplan/model/ludloff_forces.hpp"
#include "galvaplan/model/ludloff_geometry.hpp"
#include "test_support.hpp"

namespace galvaplan::model {
namespace {

using galvaplan::testing::TestFields;
using galvaplan::testing::ValidShapes;
constexpr double kPi = std::numbers::pi;

// Two computations of the same double-precision quantity by different sequences of O(20)
// operations, with cancellation of at most ~3 digits (x₋ − x₊ near φ = 0): 1e-12 relative.
constexpr double kConstructionRelTol = 1e-12;
constexpr int kGridPoints = 20000;

double GridAngle(int i) {
  return -kPi + 2.0 * kPi * (i + 0.5) / kGridPoints;
}  // open (−π, π)

TEST(LudloffForces, ClosedFormTorqueEqualsGeometricConstruction) {
  double worst = 0.0;
  for (const CellParameters& p : ValidShapes()) {
    const LudloffForces forces(p);
    for (double field : TestFields()) {
      for (int i = 0; i < kGridPoints; ++i) {
        const double phi = GridAngle(i);
        const double closed = forces.Torque(phi, field);
        const double built = TorqueByConstruction(p, phi, field);
        ASSERT_NE(built, 0.0) << "phi=" << phi;
        const double rel = std::abs(closed - built) / std::abs(built);
        worst = std::max(worst, rel);
        ASSERT_LE(rel, kConstructionRelTol)
            << "phi=" << phi << " E=" << field << " L=" << p.half_length;
      }
    }
  }
  RecordProperty("worst_relative_difference", std::to_string(worst));
  std::printf("largest closed-form vs construction relative difference: %.3g\n", worst);
}

TEST(LudloffGeometry, RootsLieOnEllipseAndBoundaryAndMatchAppendixB) {
  for (const CellParameters& p : ValidShapes()) {
    const double L = p.half_length, R = p.half_width, l = p.boundary_offset;
    for (int i = 0; i < 720; ++i) {
      const double theta = GridAngle(i * (kGridPoints / 720));
      const double s = std::sin(theta), c = std::cos(theta);
      const LudloffGeometry g = ConstructLudloffGeometry(p, theta);
      const double delta = R * R * s * s + L * L * c * c;
      for (double x : {g.x_plus, g.x_minus}) {
        const double y = (l - x * c) / s;                           // on 𝓛 (Eq. 2)
        EXPECT_NEAR(x * x / (L * L) + y * y / (R * R), 1.0, 1e-9);  // on 𝓔 (Eq. 1)
        // A root of Eq. 3, relative to the size of its terms (~ L² · L²).
        const double eq3 =
            delta * x * x - 2 * l * L * L * c * x + l * l * L * L - R * R * L * L * s * s;
        EXPECT_NEAR(eq3, 0.0, 1e-12 * std::pow(L, 4));
      }
      EXPECT_NEAR(g.x_a, l * L * L * c / delta, 1e-12 * L);               // Eq. 4
      const double w = 2 * R * L * s * std::sqrt(delta - l * l) / delta;  // Appendix B
      EXPECT_NEAR(g.w, w, 1e-12 * L);
      // Force directions: unit, tangent to the ellipse (⊥ the normal (x/L², y/R²)).
      EXPECT_NEAR(g.direction1.norm(), 1.0, 1e-14);
      EXPECT_NEAR(g.direction2.norm(), 1.0, 1e-14);
      EXPECT_NEAR(g.direction1.dot(Eigen::Vector2d(g.x_a / (L * L), g.y_a / (R * R))), 0.0,
                  1e-14 / (R * R) * L);
      // Reverse beating pushes backward (−x), normal beating forward (+x).
      EXPECT_LE(g.direction1.x(), 0.0);
      EXPECT_GE(g.direction2.x(), 0.0);
    }
  }
}

TEST(LudloffForces, TorqueTurnsTheCellTowardTheCathode) {
  // Fig. 5: τ < 0 for φ ∈ (0, π), τ > 0 for φ ∈ (−π, 0), zero at 0 and ±π.
  const LudloffForces forces{CellParameters{}};
  for (int i = 0; i < kGridPoints; ++i) {
    const double phi = GridAngle(i);
    const double tau = forces.Torque(phi, 500.0);
    EXPECT_TRUE(phi > 0 ? tau < 0 : tau > 0) << phi;
  }
  EXPECT_EQ(forces.Torque(0.0, 500.0), 0.0);
  EXPECT_NEAR(forces.Torque(kPi, 500.0), 0.0, 1e-28);
}

TEST(LudloffForces, PrintedEquation5DiffersFromItsDerivation) {
  // Eq. 5 as printed has + R² l² s² under the root; the construction gives + R² l² c². This test
  // pins the size of the difference reported in docs/model.md (at φ = 90°, 5 V/cm).
  const CellParameters p;
  const double L = p.half_length, R = p.half_width, l = p.boundary_offset;
  const double fn = 2.0 * p.f0n;  // (1 + βE) = 2 at 5 V/cm
  const auto printed = [&](double phi) {
    const double s = std::sin(phi), c = std::cos(phi);
    return -4 * L * R * R * fn * s * std::sqrt(L * L * c * c + R * R * s * s - l * l) /
           std::sqrt(std::pow(L, 4) * std::pow(c, 4) + 2 * L * L * R * R * c * c * s * s +
                     std::pow(R, 4) * std::pow(s, 4) - L * L * l * l * c * c +
                     R * R * l * l * s * s);
  };
  const double phi = kPi / 2;
  const double built = TorqueByConstruction(p, phi, 500.0);
  const double ratio = printed(phi) / built;
  // At 90°: printed/derived = R / √(R² + l²) = 12.5 / √256.25 = 0.7809.
  EXPECT_NEAR(ratio, R / std::sqrt(R * R + l * l), 1e-12);
  EXPECT_LT(ratio, 0.79);
  EXPECT_NEAR(LudloffForces(p).Torque(phi, 500.0) / built, 1.0, kConstructionRelTol);
}

TEST(LudloffForces, PropulsionFollowsEquation6FromTheConstruction) {
  for (const CellParameters& p : ValidShapes()) {
    const LudloffForces forces(p);
    for (double field : TestFields()) {
      const double fn = (1.0 + p.beta * field) * p.f0n;
      for (int i = 0; i < kGridPoints; i += 7) {
        const double phi = GridAngle(i);
        const LudloffGeometry g = ConstructLudloffGeometry(p, -phi);
        const bool outer = std::abs(p.half_length * std::cos(phi)) > p.boundary_offset;
        const double expected =
            outer ? 2.0 * fn * std::abs(g.x_a) : fn * (2.0 * p.half_length - std::abs(g.w));
        // Relative to the scale 2 n f L of F: both sides form 2L − |w|, which cancels for tiny l.
        EXPECT_NEAR(forces.Propulsion(phi, field), expected, 1e-12 * 2.0 * fn * p.half_length)
            << phi;
      }
    }
  }
}

// The tracker aims at the mirror angle sign(φ) π − φ where its plan holds the field behind the
// axis (tracking.hpp): the construction of Sec. 2.3 — its sites of action, forces and lever
// arms, not the closed form, whose cos² the claim rests on — gives that angle the same torque,
// and Eq. 6 from the construction the same propulsion.
TEST(LudloffForces, TheMirrorAngleAcrossTheAxisTurnsAndPushesAlike) {
  for (const CellParameters& p : ValidShapes()) {
    for (double field : TestFields()) {
      const double fn = (1.0 + p.beta * field) * p.f0n;
      const auto propulsion = [&](double phi) {
        const LudloffGeometry g = ConstructLudloffGeometry(p, -phi);
        const bool outer = std::abs(p.half_length * std::cos(phi)) > p.boundary_offset;
        return outer ? 2.0 * fn * std::abs(g.x_a) : fn * (2.0 * p.half_length - std::abs(g.w));
      };
      for (int i = 0; i < kGridPoints; i += 13) {
        const double phi = GridAngle(i);
        const double mirror = (phi > 0.0 ? kPi : -kPi) - phi;
        const double tau = TorqueByConstruction(p, phi, field);
        EXPECT_NEAR(TorqueByConstruction(p, mirror, field), tau,
                    kConstructionRelTol * std::abs(tau))
            << "phi=" << phi << " E=" << field;
        EXPECT_NEAR(propulsion(mirror), propulsion(phi), 1e-12 * 2.0 * fn * p.half_length)
            << "phi=" << phi << " E=" << field;
      }
    }
  }
}

TEST(LudloffForces, PropulsionIsContinuousAtTheKink) {
  for (const CellParameters& p : ValidShapes()) {
    const LudloffForces forces(p);
    const double L = p.half_length, R = p.half_width, l = p.boundary_offset;
    const double kink = forces.KinkAngle();
    EXPECT_NEAR(std::abs(L * std::cos(kink)), l, 1e-15);
    for (double base : {kink, -kink, kPi - kink, kink - kPi}) {
      // At |L cos φ| = l both branches of Eq. 6 equal 2 n f l² L / Δ (docs/model.md).
      const double s = std::sin(base);
      const double delta = l * l + R * R * s * s;
      const double fn = 2.0 * p.f0n;
      const double at_kink = 2.0 * fn * l * l * L / delta;
      const CiliaryForceDerivatives d =
          forces.EvaluateWithDerivatives(std::cos(base), std::sin(base), 500.0);
      const double slope_bound = 10.0 * std::abs(d.dpropulsion_dangle) + 1e-3 * at_kink / L;
      for (double eps : {1e-4, 1e-7, 1e-10}) {
        const double left = forces.Propulsion(base - eps, 500.0);
        const double right = forces.Propulsion(base + eps, 500.0);
        // Continuous: the jump across the kink shrinks with eps like a Lipschitz function.
        EXPECT_NEAR(left, at_kink, slope_bound * eps + 1e-12 * at_kink) << base;
        EXPECT_NEAR(right, at_kink, slope_bound * eps + 1e-12 * at_kink) << base;
      }
    }
  }
}

TEST(LudloffForces, ZeroFieldIsTheRegularState) {
  const CellParameters p;
  const LudloffForces forces(p);
  for (double phi : {0.0, 0.3, -2.0, kPi}) {
    const CiliaryForces f = forces.EvaluateAtAngle(phi, 0.0);
    EXPECT_EQ(f.torque, 0.0);
    EXPECT_DOUBLE_EQ(f.propulsion, 2.0 * p.f0n * p.boundary_offset);
  }
  EXPECT_EQ(TorqueByConstruction(p, 1.0, 0.0), 0.0);
}

TEST(LudloffForces, ForcesScaleWithOnePlusBetaE) {
  const LudloffForces forces{CellParameters{}};
  for (double phi : {0.2, 1.0, 1.5, 2.9}) {
    const CiliaryForces a = forces.EvaluateAtAngle(phi, 100.0);  // 1 + βE = 1.2
    const CiliaryForces b = forces.EvaluateAtAngle(phi, 500.0);  // 1 + βE = 2.0
    EXPECT_NEAR(b.torque / a.torque, 2.0 / 1.2, 1e-14);
    EXPECT_NEAR(b.propulsion / a.propulsion, 2.0 / 1.2, 1e-14);
  }
}

}  // namespace
}  // namespace galvaplan::model
