// Dynamics: analytic Jacobians against central finite differences, conventions, no allocation.
#include "galvaplan/model/dynamics.hpp"

#include <gtest/gtest.h>

#include "allocation_counter.hpp"

#include <Eigen/Geometry>
#include <atomic>
#include <cstdlib>
#include <new>
#include <numbers>
#include <random>

#include "test_support.hpp"

namespace galvaplan::model {
namespace {

using galvaplan::testing::kRichardsonRelTol;
using galvaplan::testing::RichardsonDifference;
using galvaplan::testing::ValidShapes;
constexpr double kPi = std::numbers::pi;

// A random state and field away from the kink of F (|cos φ_rel| = l/L), where the one-sided
// derivatives differ (|Δcos| ≥ 1e-3 keeps the difference stencil, ≤ 1e-4 rad wide, on one
// side), and with |E| ≥ 0.5 V/cm (the planners' E_min).
struct Sample {
  double x, y, vx, vy, heading, omega;
  FieldVector field;
};

std::vector<Sample> RandomSamples(const CellParameters& p, int count, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> pos(-3e-3, 3e-3), vel(-2e-3, 2e-3), ang(-kPi, kPi),
      omega(-5.0, 5.0), mag(50.0, 600.0);
  const double kink_cos = p.boundary_offset / p.half_length;
  std::vector<Sample> out;
  while (static_cast<int>(out.size()) < count) {
    Sample s{pos(rng), pos(rng), vel(rng), vel(rng), ang(rng), omega(rng), FieldVector::Zero()};
    const double psi = ang(rng), m = mag(rng);
    s.field = {m * std::cos(psi), m * std::sin(psi)};
    const double rel_cos = std::abs(std::cos(s.heading - psi));
    if (std::abs(rel_cos - kink_cos) < 1e-3) continue;
    out.push_back(s);
  }
  return out;
}

// Compares column `col` of an analytic Jacobian with a numerical one. An entry that is a sum of
// terms which nearly cancel carries the difference error of its largest term, so with
// `use_row_scale` the scale of an entry is the largest entry of its row (used for ∂f/∂E, whose
// entries are sums of an angle and a magnitude term).
template <typename Jac, typename Num>
void ExpectColumnNear(const Jac& analytic, const Num& numeric, int col, double floor,
                      bool use_row_scale = false) {
  for (int r = 0; r < analytic.rows(); ++r) {
    const double a = analytic(r, col), n = numeric[r];
    const double row = use_row_scale ? analytic.row(r).cwiseAbs().maxCoeff() : 0.0;
    const double scale = std::max({std::abs(a), std::abs(n), floor, row});
    EXPECT_NEAR(a, n, kRichardsonRelTol * scale) << "row " << r << " col " << col;
  }
}

TEST(OverdampedDynamics, JacobiansMatchCentralDifferences) {
  for (const CellParameters& p : ValidShapes()) {
    const OverdampedDynamics dyn(p);
    for (const Sample& s : RandomSamples(p, 200, 7)) {
      const OverdampedDynamics::State x(s.x, s.y, s.heading);
      OverdampedDynamics::StateJacobian A;
      OverdampedDynamics::FieldJacobian B;
      OverdampedDynamics::State f;
      dyn.Linearize(x, s.field, &f, &A, &B);
      EXPECT_TRUE(f.isApprox(dyn.Derivative(x, s.field), 1e-15));
      // Floors: the rows' natural scales (speed ~ 1e-3 m/s, turn rate ~ 1 rad/s) per unit of
      // the perturbed variable.
      const Eigen::Vector3d floor = {1e-3, 1e-3, 1.0};
      for (int i = 0; i < 3; ++i) {
        const auto num = RichardsonDifference(
            [&](const OverdampedDynamics::State& v) { return dyn.Derivative(v, s.field); }, x, i,
            1.0);
        ExpectColumnNear(A, num, i, floor.maxCoeff() * 1e-6);
      }
      for (int j = 0; j < 2; ++j) {
        const auto num = RichardsonDifference(
            [&](const FieldVector& e) { return dyn.Derivative(x, e); }, s.field, j, 100.0);
        ExpectColumnNear(B, num, j, 1e-12, true);
      }
    }
  }
}

TEST(FullDynamics, JacobiansMatchCentralDifferences) {
  for (const CellParameters& p : ValidShapes()) {
    const FullDynamics dyn(p);
    for (const Sample& s : RandomSamples(p, 200, 11)) {
      FullDynamics::State q;
      q << s.x, s.y, s.vx, s.vy, s.heading, s.omega;
      FullDynamics::StateJacobian A;
      FullDynamics::FieldJacobian B;
      FullDynamics::State f;
      dyn.Linearize(q, s.field, &f, &A, &B);
      EXPECT_TRUE(f.isApprox(dyn.Derivative(q, s.field), 1e-15));
      for (int i = 0; i < 6; ++i) {
        const auto num = RichardsonDifference(
            [&](const FullDynamics::State& v) { return dyn.Derivative(v, s.field); }, q, i, 1.0);
        ExpectColumnNear(A, num, i, 1e-9);
      }
      for (int j = 0; j < 2; ++j) {
        const auto num = RichardsonDifference(
            [&](const FieldVector& e) { return dyn.Derivative(q, e); }, s.field, j, 100.0);
        ExpectColumnNear(B, num, j, 1e-12, true);
      }
    }
  }
}

TEST(FullDynamics, LinearPartIsEquation10) {
  const CellParameters p;
  const FullDynamics dyn(p);
  FullDynamics::StateJacobian A;
  dyn.Linearize(FullDynamics::AtRest(0, 0, 0.3), FieldVector(500, 0), nullptr, &A, nullptr);
  EXPECT_EQ(A(0, 2), 1.0);
  EXPECT_EQ(A(1, 3), 1.0);
  EXPECT_EQ(A(4, 5), 1.0);
  EXPECT_DOUBLE_EQ(-A(2, 2), p.TranslationalDrag() / p.Mass());
  EXPECT_DOUBLE_EQ(-A(3, 3), p.TranslationalDrag() / p.Mass());
  EXPECT_DOUBLE_EQ(-A(5, 5), p.RotationalDrag() / p.MomentOfInertia());
}

TEST(Dynamics, OverdampedRatesAreTheFullModelsTerminalVelocities) {
  // With Ẋ = F e / D and φ̇ = τ / D' the full model's accelerations vanish (Eqs. 8, 9).
  const CellParameters p;
  const FullDynamics full(p);
  const OverdampedDynamics over(p);
  for (const Sample& s : RandomSamples(p, 50, 3)) {
    const OverdampedDynamics::State x(s.x, s.y, s.heading);
    const OverdampedDynamics::State v = over.Derivative(x, s.field);
    FullDynamics::State q;
    q << s.x, s.y, v[0], v[1], s.heading, v[2];
    const FullDynamics::State qdot = full.Derivative(q, s.field);
    EXPECT_NEAR(qdot[FullDynamics::kVelocityX], 0.0, 1e-12 * full.translational_rate() * 1e-3);
    EXPECT_NEAR(qdot[FullDynamics::kVelocityY], 0.0, 1e-12 * full.translational_rate() * 1e-3);
    EXPECT_NEAR(qdot[FullDynamics::kAngularVelocity], 0.0, 1e-12 * full.rotational_rate());
  }
}

TEST(Dynamics, OnlyTheAngleRelativeToTheFieldMatters) {
  // Rotating heading and field together rotates the velocity and leaves φ̇ unchanged.
  const OverdampedDynamics dyn{CellParameters{}};
  for (double phi : {0.0, 0.4, 2.0, -2.5, kPi}) {
    const OverdampedDynamics::State base = dyn.Derivative({0, 0, phi}, FieldVector(500, 0));
    for (double rot : {0.7, -1.9, kPi}) {
      const OverdampedDynamics::State turned = dyn.Derivative(
          {1e-3, -2e-3, phi + rot}, FieldVector(500 * std::cos(rot), 500 * std::sin(rot)));
      const Eigen::Vector2d v = Eigen::Rotation2Dd(rot) * base.head<2>();
      EXPECT_NEAR(turned[0], v[0], 1e-15);
      EXPECT_NEAR(turned[1], v[1], 1e-15);
      EXPECT_NEAR(turned[2], base[2], 1e-12 * (std::abs(base[2]) + 1e-3));
    }
  }
}

TEST(Dynamics, ZeroFieldSwimsStraightAtTheRegularSpeed) {
  const CellParameters p;
  const OverdampedDynamics dyn(p);
  const OverdampedDynamics::State v = dyn.Derivative({0, 0, 0.5}, FieldVector::Zero());
  EXPECT_NEAR(v.head<2>().norm(), p.RegularSpeed(), 1e-15);
  EXPECT_NEAR(std::atan2(v[1], v[0]), 0.5, 1e-14);
  EXPECT_EQ(v[2], 0.0);
}

TEST(Dynamics, EvaluationDoesNotAllocate) {
  const CellParameters p;
  const OverdampedDynamics over(p);
  const FullDynamics full(p);
  const OverdampedDynamics::State x(0, 0, 1.0);
  const FullDynamics::State q = FullDynamics::AtRest(0, 0, 1.0);
  OverdampedDynamics::StateJacobian A3;
  OverdampedDynamics::FieldJacobian B3;
  FullDynamics::StateJacobian A6;
  FullDynamics::FieldJacobian B6;
  OverdampedDynamics::State f3;
  FullDynamics::State f6;
  double sink = 0.0;
  const long before = galvaplan::testing::AllocationCount();
  for (int i = 0; i < 1000; ++i) {
    const FieldVector e(500.0 * std::cos(0.01 * i), 500.0 * std::sin(0.01 * i));
    sink += over.Derivative(x, e)[2] + full.Derivative(q, e)[5];
    over.Linearize(x, e, &f3, &A3, &B3);
    full.Linearize(q, e, &f6, &A6, &B6);
    sink += A3(0, 2) + B6(5, 1) + f3[0] + f6[0] + B3(0, 0) + A6(2, 4);
  }
  EXPECT_EQ(galvaplan::testing::AllocationCount(), before);
  EXPECT_TRUE(std::isfinite(sink));
}

}  // namespace
}  // namespace galvaplan::model

#include <unsupported/Eigen/AutoDiff>

namespace galvaplan::model {
namespace {

TEST(OverdampedDynamics, TemplatedRatesMatchTheAnalyticJacobian) {
  // RatesT differentiated by forward-mode AD must equal Linearize's hand-derived Jacobians.
  using Ad = Eigen::AutoDiffScalar<Eigen::Vector3d>;
  const OverdampedDynamics dyn{CellParameters{}};
  for (const Sample& s : RandomSamples(CellParameters{}, 200, 5)) {
    const auto r =
        dyn.RatesT<Ad>(Ad(s.heading, 3, 0), Ad(s.field.x(), 3, 1), Ad(s.field.y(), 3, 2));
    OverdampedDynamics::StateJacobian A;
    OverdampedDynamics::FieldJacobian B;
    OverdampedDynamics::State f;
    dyn.Linearize({s.x, s.y, s.heading}, s.field, &f, &A, &B);
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(r[i].value(), f[i], 1e-14 * (std::abs(f[i]) + 1e-3));
      const double scale = std::abs(A(i, 2)) + B.row(i).cwiseAbs().maxCoeff() * 500.0 + 1e-9;
      EXPECT_NEAR(r[i].derivatives()[0], A(i, 2), 1e-10 * scale);
      EXPECT_NEAR(r[i].derivatives()[1], B(i, 0), 1e-10 * scale / 500.0);
      EXPECT_NEAR(r[i].derivatives()[2], B(i, 1), 1e-10 * scale / 500.0);
    }
  }
}

TEST(LudloffForces, KinkSmoothingIsLocalSmoothAndSmall) {
  const CellParameters p;
  const double width = 0.01;  // band |L²c² − l²| < 0.01 l²
  const LudloffForces exact(p), smooth(p, width);
  const double kink = exact.KinkAngle();
  double worst = 0.0;
  for (int i = -2000; i <= 2000; ++i) {
    const double phi = kink + 1e-5 * i;  // ±0.02 rad around the kink
    const double dF = smooth.Propulsion(phi, 500.0) - exact.Propulsion(phi, 500.0);
    const double z = std::pow(p.half_length * std::cos(phi), 2) - std::pow(p.boundary_offset, 2);
    if (std::abs(z) >= width * std::pow(p.boundary_offset, 2)) {
      EXPECT_EQ(dF, 0.0) << phi;
    }
    worst = std::max(worst, std::abs(dF));
    EXPECT_EQ(smooth.Torque(phi, 500.0), exact.Torque(phi, 500.0));
  }
  // The band is 2.6e-4 rad wide around the kink; F's slopes there are ~4e-10 N/rad, so the
  // blend moves F by at most ~1e-13 N (1e-3 of F).
  EXPECT_LT(worst, 1e-3 * exact.Propulsion(kink, 500.0));
  EXPECT_GT(worst, 0.0);
  // And it is differentiable: the derivative is continuous across the kink.
  const auto left =
      smooth.EvaluateWithDerivatives(std::cos(kink - 1e-7), std::sin(kink - 1e-7), 500.0);
  const auto right =
      smooth.EvaluateWithDerivatives(std::cos(kink + 1e-7), std::sin(kink + 1e-7), 500.0);
  EXPECT_NEAR(left.dpropulsion_dangle, right.dpropulsion_dangle,
              1e-3 * std::abs(left.dpropulsion_dangle) + 1e-15);
}

}  // namespace
}  // namespace galvaplan::model
