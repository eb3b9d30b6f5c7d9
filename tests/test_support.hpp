// Helpers shared by the test suites: shapes to sweep over and named tolerances.
#pragma once

#include <cmath>
#include <limits>
#include <vector>

#include "galvaplan/model/cell_parameters.hpp"

namespace galvaplan::testing {

inline constexpr double kMachineEpsilon = std::numeric_limits<double>::epsilon();

/// Plain central differences with step h = ε^(1/3) have truncation error (h/ℓ)² and rounding
/// error ε/h, where ℓ is the angular scale on which τ and F vary: both ~ε^(2/3) ≈ 4e-11 for
/// ℓ ~ 1 rad. 1e-6 leaves margin down to ℓ ~ 0.01 rad.
inline constexpr double kFiniteDifferenceRelTol = 1e-6;
inline const double kFiniteDifferenceStep = std::cbrt(kMachineEpsilon);

/// Jacobians are checked with Richardson-extrapolated central differences
/// D = (4 D(h/2) − D(h)) / 3, truncation error (h/ℓ)⁴, rounding ~ε/h. The shape with l close to
/// R has ℓ = √(R² − l²)/L ≈ 0.03 rad near φ = ±90°; with h = 1e-4 (relative to the variable's
/// scale) truncation is ≲ (1e-4/0.03)⁴ ≈ 1e-10 and rounding ≈ 2e-12, so 1e-7 is a safe bound
/// that still catches any wrong term (an error in a derivative shows up at O(1)).
inline constexpr double kRichardsonStep = 1e-4;
inline constexpr double kRichardsonRelTol = 1e-7;

/// Richardson-extrapolated central difference of f along coordinate i of v, step
/// kRichardsonStep·max(|v_i|, scale).
template <typename F, typename V>
auto RichardsonDifference(const F& f, const V& v, int i, double scale) {
  const double h = kRichardsonStep * std::max(std::abs(v[i]), scale);
  auto central = [&](double step) {
    V plus = v, minus = v;
    plus[i] += step;
    minus[i] -= step;
    return ((f(plus) - f(minus)) / (2.0 * step)).eval();
  };
  return ((4.0 * central(0.5 * h) - central(h)) / 3.0).eval();
}

/// Valid shapes: Table 1, a stubby cell, a slender one, l close to R, and a tiny l.
inline std::vector<model::CellParameters> ValidShapes() {
  std::vector<model::CellParameters> shapes;
  auto make = [](double L, double R, double l) {
    model::CellParameters p;
    p.half_length = L;
    p.half_width = R;
    p.boundary_offset = l;
    return p;
  };
  shapes.push_back(model::CellParameters::TableOne());
  shapes.push_back(make(30e-6, 20e-6, 5e-6));
  shapes.push_back(make(80e-6, 10e-6, 8e-6));
  shapes.push_back(make(50e-6, 12.5e-6, 12.4e-6));
  shapes.push_back(make(50e-6, 12.5e-6, 0.1e-6));
  return shapes;
}

/// Field magnitudes [V/m]: 0.1, 1, 4.1 (Fig. 12), 5 and 6 V/cm.
inline std::vector<double> TestFields() {
  return {10.0, 100.0, 410.0, 500.0, 600.0};
}

}  // namespace galvaplan::testing
