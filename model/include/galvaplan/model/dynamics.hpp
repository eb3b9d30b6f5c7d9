// Equations of motion of the cell, written once as ẋ = f(x, E) with analytic Jacobians.
//
// Ogawa et al. (2006), Sec. 2.5. F(φ_rel, |E|) and τ(φ_rel, |E|) are the ciliary propulsion
// and torque of ludloff_forces.hpp, e = (cos φ, sin φ) the cell axis, φ_rel = φ − ψ.
//
// FullDynamics — the 6-state model of Eq. 10, q = (X, Y, Ẋ, Ẏ, φ, φ̇):
//   M Ẍ + D Ẋ = F e                                                            (Eq. 8)
//   I φ̈ + D' φ̇ = τ                                                             (Eq. 9)
//   q̇ = A q + B(q):  A has the kinematic ones and the drag rates −D/M, −D'/I;
//                    B = (0, 0, F cos φ / M, F sin φ / M, 0, τ / I)            (Eq. 10)
//
// OverdampedDynamics — inertia dropped (Re ≈ 0.1, M/D ≈ 0.14 ms, I/D' ≈ 19 µs), x = (X, Y, φ):
//   Ẋ = F cos φ / D,   Ẏ = F sin φ / D,   φ̇ = τ / D'.
//
// Jacobians: ∂f/∂x and ∂f/∂E with E = (Ex, Ey) in V/m, through
//   ∂φ_rel/∂φ = 1,  ∂φ_rel/∂Ex = Ey/|E|²,  ∂φ_rel/∂Ey = −Ex/|E|²,  ∂|E|/∂E = E/|E|.
// At |E| = 0 the regular state applies (τ = 0, F = 2 f0n l); ∂f/∂E does not exist there and is
// reported as zero. Evaluation never allocates (fixed-size Eigen types only).
#pragma once

#include <Eigen/Core>

#include "galvaplan/model/cell_parameters.hpp"
#include "galvaplan/model/field.hpp"
#include "galvaplan/model/ludloff_forces.hpp"

namespace galvaplan::model {

/// Lab-frame field vector (Ex, Ey) [V/m].
using FieldVector = Eigen::Vector2d;

class OverdampedDynamics {
 public:
  static constexpr int kStateSize = 3;
  enum Index { kX = 0, kY = 1, kHeading = 2 };
  using State = Eigen::Matrix<double, 3, 1>;
  using StateJacobian = Eigen::Matrix<double, 3, 3>;
  using FieldJacobian = Eigen::Matrix<double, 3, 2>;

  /// Throws std::invalid_argument when `params` is invalid. `kink_smoothing`: see
  /// LudloffForces (0, the default, is the exact model).
  explicit OverdampedDynamics(const CellParameters& params, double kink_smoothing = 0.0);

  /// ẋ = f(x, E).
  [[nodiscard]] State Derivative(const State& x, const FieldVector& field) const {
    return Rates(x[kHeading], field);
  }
  /// (Ẋ, Ẏ, φ̇) of a cell whose axis points at `heading` (the right-hand side, which does not
  /// depend on X, Y). Simulations with a swaying axis (Sec. 3.5) call it with the swayed angle.
  [[nodiscard]] State Rates(double heading, const FieldVector& field) const;
  /// ẋ, ∂f/∂x and ∂f/∂E at (x, E). Any output pointer may be null.
  void Linearize(const State& x, const FieldVector& field, State* derivative, StateJacobian* dfdx,
                 FieldJacobian* dfde) const;

  /// Rates for any scalar type T (automatic differentiation): the same closed form as Rates.
  template <typename T>
  [[nodiscard]] Eigen::Matrix<T, 3, 1> RatesT(const T& heading, const T& ex, const T& ey) const {
    return RatesWith(forces_.shape(), inv_drag_, inv_rotational_drag_, heading, ex, ey);
  }
  /// The overdamped rates for a shape's constants and drags of any scalar type K (a calibration
  /// differentiates them with respect to the cell's parameters) and arguments of type T (to which
  /// K converts): (F cos φ / D, F sin φ / D, τ / D') at the relative angle of (ex, ey). At
  /// |E| = 0 the regular state (no torque); its derivatives there are zero, not NaN.
  template <typename T, typename K>
  [[nodiscard]] static Eigen::Matrix<T, 3, 1> RatesWith(const LudloffForces::Shape<K>& shape,
                                                        const K& inv_drag,
                                                        const K& inv_rotational_drag,
                                                        const T& heading, const T& ex,
                                                        const T& ey) {
    using std::cos;
    using std::sin;
    using std::sqrt;
    const T c = cos(heading), s = sin(heading);
    const T m2 = ex * ex + ey * ey;
    T rel_c = c, rel_s = T(0.0 * s), magnitude = T(0.0 * c);
    if (m2 > 0.0) {
      magnitude = sqrt(m2);
      rel_c = (ex * c + ey * s) / magnitude;
      rel_s = (ex * s - ey * c) / magnitude;
    }
    const auto f = LudloffForces::Evaluate(shape, rel_c, rel_s, magnitude);
    const T speed = f.propulsion * inv_drag;
    return {speed * c, speed * s, f.torque * inv_rotational_drag};
  }

  [[nodiscard]] const LudloffForces& forces() const { return forces_; }
  [[nodiscard]] const CellParameters& parameters() const { return forces_.parameters(); }
  [[nodiscard]] double translational_drag() const { return drag_; }
  [[nodiscard]] double rotational_drag() const { return rotational_drag_; }

 private:
  LudloffForces forces_;
  double drag_;             // D
  double rotational_drag_;  // D'
  double inv_drag_, inv_rotational_drag_;
};

class FullDynamics {
 public:
  static constexpr int kStateSize = 6;
  enum Index { kX = 0, kY = 1, kVelocityX = 2, kVelocityY = 3, kHeading = 4, kAngularVelocity = 5 };
  using State = Eigen::Matrix<double, 6, 1>;
  using StateJacobian = Eigen::Matrix<double, 6, 6>;
  using FieldJacobian = Eigen::Matrix<double, 6, 2>;

  /// Throws std::invalid_argument when `params` is invalid.
  explicit FullDynamics(const CellParameters& params);

  /// q̇ = A q + B(q) (Eq. 10).
  [[nodiscard]] State Derivative(const State& q, const FieldVector& field) const;
  /// q̇, ∂f/∂q and ∂f/∂E at (q, E). Any output pointer may be null.
  void Linearize(const State& q, const FieldVector& field, State* derivative, StateJacobian* dfdq,
                 FieldJacobian* dfde) const;

  /// Forcing accelerations (F cos φ / M, F sin φ / M, τ / I) at heading φ: the nonlinear
  /// part B(q) of Eq. 10, for integrators that treat the linear drag exactly.
  [[nodiscard]] Eigen::Vector3d Forcing(double heading, const FieldVector& field) const;

  /// Drag rates D/M [1/s] and D'/I [1/s] (the diagonal of −A).
  [[nodiscard]] double translational_rate() const { return translational_rate_; }
  [[nodiscard]] double rotational_rate() const { return rotational_rate_; }
  [[nodiscard]] double mass() const { return mass_; }
  [[nodiscard]] double moment_of_inertia() const { return inertia_; }
  [[nodiscard]] const LudloffForces& forces() const { return forces_; }
  [[nodiscard]] const CellParameters& parameters() const { return forces_.parameters(); }

  /// The full state at rest (zero velocities) for position (x, y) and heading φ.
  [[nodiscard]] static State AtRest(double x, double y, double heading);

 private:
  LudloffForces forces_;
  double mass_, inertia_;
  double translational_rate_, rotational_rate_;  // D/M, D'/I
  double inv_mass_, inv_inertia_;
};

}  // namespace galvaplan::model
