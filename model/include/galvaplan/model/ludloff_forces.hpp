// Torque and propulsion produced by the cilia under the Ludloff phenomenon, in closed form.
//
// Ogawa et al. (2006), Secs. 2.3–2.4. φ is the cell axis relative to the field direction
// (φ = heading − ψ, design.md §2), s = sin φ, c = cos φ, θ = −φ the field angle in the cell frame.
// With the ciliary force per unit edge length n f = (1 + β|E|) f0n and a = L² − R²:
//
//   Δ = L²c² + R²s² = R² + a c²          (the coefficient of x² in Eq. 3)
//   x_a = l L² c / Δ                       (Eq. 4, midpoint of the roots x±)
//   |w| = 2 R L |s| √(Δ − l²) / Δ           (Appendix B, height of the trapezoid)
//
// Torque (Sec. 2.3, τ = r1×F1 + r2×F2 with F_i = f n w e_i):
//
//   τ(φ) = − 4 L R² n f · s · √(Δ − l²) / √(Δ² − a l² c²)                         (Eq. 5*)
//
// * Eq. 5 as printed has "+ R² l² s²" in place of "+ R² l² c²" under the root. The geometric
//   construction gives c² (docs/model.md derives it; tests/ludloff_test.cpp checks it to 1e-12),
//   and so does the paper's own slope Q at φ = 0 (Sec. 3.3). The code follows the derivation.
//
// Forward propulsion along the cell axis (Eq. 6):
//
//   F = 2 n f |x_a|          when |L cos θ| > l,
//   F = n f (2L − |w|)       when |L cos θ| < l;   both give 2 n f l² L / Δ at |L cos θ| = l.
//
// F is continuous with a kink at |cos φ| = l/L (φ ≈ ±78.5° for Table 1). τ is smooth; both are
// proportional to (1 + β|E|). Derivatives with respect to φ and |E| are exact.
//
// Zero field (design.md §2): the paper's torque is defined only for E ≠ 0. At |E| = 0 the cell
// is in the regular state: τ = 0 and F = 2 f0n l, independent of φ (all derivatives zero).
#pragma once

#include <cmath>

#include "galvaplan/model/cell_parameters.hpp"

namespace galvaplan::model {

/// Torque τ_z [N·m] and propulsion F [N] at one relative angle and field magnitude.
struct CiliaryForces {
  double torque = 0.0;
  double propulsion = 0.0;
};

/// CiliaryForces plus their partial derivatives with respect to the relative angle φ [rad] and
/// the field magnitude |E| [V/m].
struct CiliaryForceDerivatives {
  double torque = 0.0;
  double dtorque_dangle = 0.0;
  double dtorque_dmagnitude = 0.0;
  double propulsion = 0.0;
  double dpropulsion_dangle = 0.0;
  double dpropulsion_dmagnitude = 0.0;
};

/// Closed-form ciliary torque and propulsion of one cell shape. Construct once (it caches the
/// shape's constants); evaluation is allocation-free and thread-safe.
class LudloffForces {
 public:
  /// Throws std::invalid_argument when `params` is invalid.
  explicit LudloffForces(const CellParameters& params);

  /// Forces at relative angle φ given as (cos φ, sin φ), which must lie on the unit circle, and
  /// field magnitude |E| ≥ 0 [V/m].
  [[nodiscard]] CiliaryForces Evaluate(double cos_angle, double sin_angle,
                                       double field_magnitude) const {
    if (!(field_magnitude > 0.0)) return {0.0, regular_propulsion_};
    const double nf = f0n_ * (1.0 + beta_ * field_magnitude);
    const double c = cos_angle, s = sin_angle;
    const double cc = c * c;
    const double delta = r2_ + a_ * cc;
    const double g = delta - l2_;
    const double h = delta * delta - al2_ * cc;
    CiliaryForces out;
    out.torque = -torque_coefficient_ * nf * s * std::sqrt(g / h);
    if (big_l2_ * cc > l2_) {
      out.propulsion = 2.0 * nf * l_big_l2_ * std::abs(c) / delta;
    } else {
      out.propulsion = nf * (two_l_ - two_rl_ * std::abs(s) * std::sqrt(g) / delta);
    }
    return out;
  }

  [[nodiscard]] CiliaryForceDerivatives EvaluateWithDerivatives(double cos_angle, double sin_angle,
                                                                double field_magnitude) const;

  /// Convenience: the same at a relative angle φ [rad].
  [[nodiscard]] CiliaryForces EvaluateAtAngle(double relative_angle, double field_magnitude) const {
    return Evaluate(std::cos(relative_angle), std::sin(relative_angle), field_magnitude);
  }
  [[nodiscard]] double Torque(double relative_angle, double field_magnitude) const {
    return EvaluateAtAngle(relative_angle, field_magnitude).torque;
  }
  [[nodiscard]] double Propulsion(double relative_angle, double field_magnitude) const {
    return EvaluateAtAngle(relative_angle, field_magnitude).propulsion;
  }

  /// |φ| ∈ (0, π/2) where |L cos φ| = l: the kink of F (Eq. 6), acos(l/L).
  [[nodiscard]] double KinkAngle() const;
  /// F in the regular state (|E| = 0): 2 f0n l [N].
  [[nodiscard]] double RegularPropulsion() const { return regular_propulsion_; }
  [[nodiscard]] const CellParameters& parameters() const { return params_; }

 private:
  CellParameters params_;
  double f0n_, beta_;
  double r2_, a_, l2_, al2_, big_l2_;
  double torque_coefficient_;  // 4 L R²
  double l_big_l2_;            // l L²
  double two_l_, two_rl_;      // 2L, 2RL
  double regular_propulsion_;  // 2 f0n l
};

}  // namespace galvaplan::model
