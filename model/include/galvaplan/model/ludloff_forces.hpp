// Torque and propulsion produced by the cilia under the Ludloff phenomenon, in closed form.
//
// Ogawa et al. (2006), Secs. 2.3–2.4. φ is the cell axis relative to the field direction
// (φ = heading − ψ, docs/architecture.md, units and conventions), s = sin φ, c = cos φ, θ = −φ the
// field angle in the cell frame. With the ciliary force per unit edge length n f = (1 + β|E|) f0n
// and a = L² − R²:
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
// Zero field (docs/architecture.md, units and conventions): the paper's torque is defined only for
// E ≠ 0. At |E| = 0 the cell is in the regular state: τ = 0 and F = 2 f0n l, independent of φ (all
// derivatives zero).
#pragma once

#include <cmath>
#include <type_traits>
#include <utility>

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
  /// Throws std::invalid_argument when `params` is invalid. `kink_smoothing` ≥ 0 (default 0:
  /// the exact model) blends the two branches of F over |L²cos²φ − l²| < kink_smoothing · l²
  /// with a C² smoothstep, for gradient-based optimizers; docs/optimal_control.md bounds its
  /// effect. EvaluateWithDerivatives then differentiates the blend too.
  explicit LudloffForces(const CellParameters& params, double kink_smoothing = 0.0);

  /// Forces at relative angle φ given as (cos φ, sin φ), which must lie on the unit circle, and
  /// field magnitude |E| ≥ 0 [V/m].
  [[nodiscard]] CiliaryForces Evaluate(double cos_angle, double sin_angle,
                                       double field_magnitude) const {
    const auto f = EvaluateT<double>(cos_angle, sin_angle, field_magnitude);
    return {f.torque, f.propulsion};
  }

  /// The same closed form for any scalar type T with the arithmetic, sqrt and abs of double
  /// (e.g. Eigen::AutoDiffScalar, for exact derivatives of any order). The one place the
  /// formulas above are written. With kink smoothing (see below) F blends its two branches.
  template <typename T>
  struct ForcesT {
    T torque;
    T propulsion;
  };
  template <typename T>
  [[nodiscard]] ForcesT<T> EvaluateT(const T& c, const T& s, const T& field_magnitude) const {
    return Evaluate(shape_, c, s, field_magnitude);
  }

  /// The shape's constants, for any scalar type K: what the closed form needs of L, R, l, f0n
  /// and β. A calibration differentiates the forces with respect to the cell's parameters by
  /// making them of an automatic-differentiation type (calibration/).
  template <typename K>
  struct Shape {
    K f0n, beta;
    K r2, a, l2, al2, big_l2;  // R², L² − R², l², (L² − R²) l², L²
    K torque_coefficient;      // 4 L R²
    K l_big_l2;                // l L²
    K two_l, two_rl;           // 2L, 2RL
    K regular_propulsion;      // 2 f0n l
    double kink_band = 0.0;    // kink_smoothing · l² [m²]
  };
  /// The constants of half-length L, half-width R, boundary offset l [m], f0n [N/m] and β [m/V].
  template <typename K>
  static Shape<K> MakeShape(const K& L, const K& R, const K& l, const K& f0n, const K& beta,
                            double kink_smoothing) {
    Shape<K> k;
    k.f0n = f0n;
    k.beta = beta;
    k.r2 = R * R;
    k.big_l2 = L * L;
    k.a = k.big_l2 - k.r2;
    k.l2 = l * l;
    k.al2 = k.a * k.l2;
    k.torque_coefficient = 4.0 * L * k.r2;
    k.l_big_l2 = l * k.big_l2;
    k.two_l = 2.0 * L;
    k.two_rl = 2.0 * R * L;
    k.regular_propulsion = 2.0 * f0n * l;
    k.kink_band = kink_smoothing * Value(k.l2);
    return k;
  }
  /// The closed form above at (cos φ, sin φ) and |E| for the constants `k`: the one place the
  /// formulas are written. T is the arguments' (and the result's) scalar; K, the constants',
  /// converts to T.
  template <typename T, typename K>
  static ForcesT<T> Evaluate(const Shape<K>& k, const T& c, const T& s, const T& field_magnitude) {
    using std::sqrt;
    // |x| by its sign (Eigen's abs does not compile for nested AutoDiff scalars).
    const auto abs = [](const T& x) { return x < 0.0 ? T(-x) : T(x); };
    if (!(field_magnitude > 0.0)) return {T(0.0 * c), T(0.0 * c + k.regular_propulsion)};
    const T nf = k.f0n * (1.0 + k.beta * field_magnitude);
    const T cc = c * c;
    const T delta = k.r2 + k.a * cc;
    const T g = delta - k.l2;
    const T h = delta * delta - k.al2 * cc;
    ForcesT<T> out{-k.torque_coefficient * nf * s * sqrt(g / h), T(0.0 * c)};
    const T z = k.big_l2 * cc - k.l2;  // > 0: the |L cos θ| > l branch of Eq. 6
    const auto outer = [&] { return T(2.0 * nf * k.l_big_l2 * abs(c) / delta); };
    const auto inner = [&] { return T(nf * (k.two_l - k.two_rl * abs(s) * sqrt(g) / delta)); };
    if (k.kink_band > 0.0 && abs(z) < k.kink_band) {
      // C² quintic smoothstep σ from the inner (z = −band) to the outer (z = +band) branch.
      const T t = 0.5 * (z / k.kink_band + 1.0);
      const T sigma = t * t * t * (t * (6.0 * t - 15.0) + 10.0);
      out.propulsion = sigma * outer() + (1.0 - sigma) * inner();
    } else {
      out.propulsion = z > 0.0 ? outer() : inner();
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
  [[nodiscard]] double RegularPropulsion() const { return shape_.regular_propulsion; }
  [[nodiscard]] const CellParameters& parameters() const { return params_; }
  /// The shape's constants (for Evaluate on them).
  [[nodiscard]] const Shape<double>& shape() const { return shape_; }

 private:
  template <typename K>
  static double Value(const K& v) {
    if constexpr (std::is_arithmetic_v<K>) {
      return static_cast<double>(v);
    } else {
      return Value(v.value());
    }
  }

  CellParameters params_;
  Shape<double> shape_;
};

}  // namespace galvaplan::model
