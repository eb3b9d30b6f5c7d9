// Integrators of the cell's equations of motion under a field schedule.
//
// ExponentialIntegrator — the full 6-state model (Eq. 10), q̇ = A q + N(q, t). The drag terms
// are linear and stiff (D/M ≈ 7,200 /s, D'/I ≈ 53,900 /s against motion on a scale of seconds);
// the forcing N = (0, 0, F cos φ / M, F sin φ / M, 0, τ / I) depends only on φ and t. The scheme
// is the fourth-order exponential Runge–Kutta method of Cox & Matthews (ETDRK4, J. Comput.
// Phys. 176, 2002) in φ-function form: the linear part is integrated exactly, the forcing by
// stages at t, t + h/2, t + h. A is block diagonal with blocks [[0, 1], [0, −k]] for (X, Ẋ),
// (Y, Ẏ) and (φ, φ̇); for such a block and z = −kh
//   e^{hA} (p, v) = (p + h φ₁(z) v, e^z v),    φ_j(hA) (0, n) = (h φ_{j+1}(z) n, φ_j(z) n),
// with the scalar φ_j(z) = Σ_m z^m / (m + j)!, so every matrix function is a handful of scalars
// computed once per step size. Stability does not depend on k: the step is limited only by the
// accuracy of the slow motion (docs/simulation.md gives the measured order and error). The
// implementation works in the slow–fast coordinates (p + v/k, v), where the blocks are diagonal;
// ETDRK4 is invariant under that change of variables.
//
// AdaptiveIntegrator — the overdamped 3-state model, by the Dormand–Prince 5(4) pair with
// error control on every component (relative tolerance plus absolute tolerances for positions
// and heading) and FSAL.
//
// OverdampedStepper — one fixed Dormand–Prince step of the overdamped model under a field linear
// across the step, for propagators that advance a state by a known interval (planners/).
//
// Both integrators step exactly onto every row time of the schedule and every output time, locate
// events by re-stepping (simulation.hpp), and never allocate per step (outputs are reserved up
// front). An optional SwayPath (sway.hpp) makes the cilia act at the swayed axis angle (Sec. 3.5).
#pragma once

#include "galvaplan/model/dynamics.hpp"
#include "galvaplan/model/field_schedule.hpp"
#include "galvaplan/model/simulation.hpp"
#include "galvaplan/model/sway.hpp"

namespace galvaplan::model {

class ExponentialIntegrator {
 public:
  struct Options {
    /// Largest step [s]. 5 ms gives a final-position error of 7.5e-4 µm on the 3 s U-turn of
    /// Fig. 12 (docs/simulation.md): fourth order down to ~10 ms, then a first-order term of
    /// ~3e-6 µm per ms of step from the inertial lag of the heading (see the docs).
    double max_step = 5.0e-3;
    /// Throws std::invalid_argument naming the option when invalid.
    void Validate() const;
  };

  explicit ExponentialIntegrator(const FullDynamics& dynamics)
      : ExponentialIntegrator(dynamics, Options{}) {}
  ExponentialIntegrator(const FullDynamics& dynamics, const Options& options);

  [[nodiscard]] SimulationResult<FullDynamics::State> Simulate(
      const FullDynamics::State& initial, const FieldSchedule& schedule,
      const SimulationOptions& options, const SwayPath* sway = nullptr) const;

  [[nodiscard]] const Options& options() const { return options_; }
  [[nodiscard]] const FullDynamics& dynamics() const { return dynamics_; }

 private:
  FullDynamics dynamics_;
  Options options_;
};

class AdaptiveIntegrator {
 public:
  struct Options {
    double relative_tolerance = 1.0e-8;   ///< per step, on |X|, |Y|, |φ|
    double position_tolerance = 1.0e-10;  ///< absolute, on X and Y [m] (0.1 nm)
    double heading_tolerance = 1.0e-10;   ///< absolute, on φ [rad]
    double initial_step = 1.0e-3;         ///< [s]
    double max_step = 0.25;               ///< [s]
    long max_steps = 10'000'000;          ///< accepted + rejected; more is an error
    /// Throws std::invalid_argument naming the option when invalid.
    void Validate() const;
  };

  explicit AdaptiveIntegrator(const OverdampedDynamics& dynamics)
      : AdaptiveIntegrator(dynamics, Options{}) {}
  AdaptiveIntegrator(const OverdampedDynamics& dynamics, const Options& options);

  /// Throws std::runtime_error if max_steps is exceeded or the step size underflows.
  [[nodiscard]] SimulationResult<OverdampedDynamics::State> Simulate(
      const OverdampedDynamics::State& initial, const FieldSchedule& schedule,
      const SimulationOptions& options, const SwayPath* sway = nullptr) const;

  [[nodiscard]] const Options& options() const { return options_; }
  [[nodiscard]] const OverdampedDynamics& dynamics() const { return dynamics_; }

 private:
  OverdampedDynamics dynamics_;
  Options options_;
};

/// One fixed Dormand–Prince 5 step of the overdamped model (the same stages as
/// AdaptiveIntegrator) under a field that is linear in time across the step, from `field_begin`
/// at its start to `field_end` at its end. For propagators that step a planning state by a
/// known short interval (the OMPL planners): no schedule, no outputs, no allocation.
class OverdampedStepper {
 public:
  explicit OverdampedStepper(const OverdampedDynamics& dynamics);

  /// The state h seconds after `x` (h > 0; the caller keeps h small against the turning time,
  /// ~0.1 s: the local error is O(h⁶)).
  [[nodiscard]] OverdampedDynamics::State Step(const OverdampedDynamics::State& x,
                                               const FieldVector& field_begin,
                                               const FieldVector& field_end, double h) const;

  [[nodiscard]] const OverdampedDynamics& dynamics() const { return dynamics_; }

 private:
  OverdampedDynamics dynamics_;
};

/// Pose of a full or an overdamped state.
inline Pose PoseOf(const FullDynamics::State& q) {
  return {q[FullDynamics::kX], q[FullDynamics::kY], q[FullDynamics::kHeading]};
}
inline Pose PoseOf(const OverdampedDynamics::State& x) {
  return {x[OverdampedDynamics::kX], x[OverdampedDynamics::kY], x[OverdampedDynamics::kHeading]};
}

}  // namespace galvaplan::model
