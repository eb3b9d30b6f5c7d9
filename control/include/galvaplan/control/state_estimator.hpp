// StateEstimator: what a controller needs to know of the cell, from the camera's body-axis frames.
//
// The cell the planner models swims along its axis and turns by the ciliary torque (the
// overdamped model, dynamics.hpp); in the dish its axis also sways (Sec. 3.5, sway.hpp), and
// the cilia act at the swayed body axis b = φ + φ̄(t) (the brown noise factor (1 + N), ~1e-8, is
// neglected). Written in b, with the sway's phase θ and two scale factors for the cell's
// mismatch, the estimator's state is s = (X, Y, b, θ, k_v, k_τ):
//   Ẋ = k_v F(b − ψ, |E_c|) cos b / D,   Ẏ = k_v F(b − ψ, |E_c|) sin b / D             (Eq. 8)
//   ḃ = k_τ τ(b − ψ, |E_c|) / D' + φ̄'(t; θ)                                             (Eq. 9)
//   φ̄(t; θ) = arctan(−a sin u),  φ̄' = −a ω cos u / (1 + a² sin² u),  u = ω t + θ    (Sec. 3.5)
//   θ̇ = 0,  k̇_v = k̇_τ = 0  (random walks in the filter),
// with F, τ the nominal cell's propulsion and torque (Eqs. 5, 6), ψ the direction of the field
// the cell acts on, E_c (the commanded field, through the rig's first-order response lag when
// it has one), ω and a = ω V_Ȳ / V_X̄ the sway the rig knows. The camera measures z = (X, Y, b)
// + noise, a linear measurement (the angle's innovation wrapped to (−π, π]).
//
// The filter. An extended Kalman filter on s, stepped at the loop's tick Δ with the field
// applied over each tick: the mean by the midpoint rule, the covariance by P ← A P Aᵀ + Q Δ
// with A = I + Δ ∂f/∂s (analytic, tested against finite differences). The sway's phase is not
// observable from one frame (b = φ + φ̄ has two unknowns) and the posterior over θ is
// multi-modal, so a bank of M filters starts from θ_i = 2π i / M (σ_θ = π / M each); each frame
// updates all of them, each accumulates the log-likelihood of its innovations (plus the prior
// of the scenario's start heading on φ = b − φ̄ at the first frame), and the estimate is the
// most likely filter's. `phase_confidence` is its posterior weight among the bank.
//
// Latency. A frame taken at t_f reaches the controller at t_f + latency. The bank is kept at
// the oldest moment a frame still to come can have been taken (now − latency): between frames
// it takes one tick's step per call with the fields the controller applied then (kept in a
// ring buffer), so that on a frame's arrival it is at t_f, is updated, and the estimate is the
// best filter's mean predicted from t_f to now (the mean only, with the same fields). Between
// frames the prediction to now advances one tick per call. Without frames the bank follows
// now − (buffer span), so a lost camera degrades to dead reckoning.
//
// Without sway (the context has none) θ and φ̄ drop out: one filter, b = φ. Update allocates
// nothing and throws nothing; Reset sizes every buffer.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <optional>
#include <vector>

#include "galvaplan/control/controller.hpp"
#include "galvaplan/model/dynamics.hpp"

namespace galvaplan::control {

/// The estimate at a moment.
struct StateEstimate {
  double time = 0.0;                                   ///< the moment [s]
  bool valid = false;                                  ///< false before the first frame
  Eigen::Vector2d position = Eigen::Vector2d::Zero();  ///< centre [m]
  double body_angle = 0.0;                             ///< b [rad], continuous (not wrapped)
  double mean_axis = 0.0;           ///< φ = b − φ̄: the sway's mean axis [rad]
  double sway_phase = 0.0;          ///< θ [rad] in (−π, π]
  double sway_angle = 0.0;          ///< φ̄(t) [rad]
  double sway_rate = 0.0;           ///< φ̄'(t) [rad/s]: the turning the sway adds to b
  double sway_acceleration = 0.0;   ///< φ̄''(t) [rad/s²] (model::SwayPath::SpiralAcceleration's)
  double speed_scale = 1.0;         ///< k_v
  double torque_scale = 1.0;        ///< k_τ
  double torque_scale_sigma = 0.0;  ///< the best filter's standard deviation of k_τ
  double phase_confidence =
      0.0;  ///< posterior weight of the chosen phase hypothesis (1 without sway)
  FieldVector acting_field = FieldVector::Zero();  ///< E_c [V/m]
};

/// The cell the estimator's scales describe: `nominal` (the cell its model was built on, or any
/// cell planned in its place) with its propulsion and torque scaled by k_v and k_τ — F and τ are
/// both ∝ f0n (Eqs. 5, 6) and D' ∝ δ, so f0n ← k_v f0n and δ ← δ k_v / k_τ give a cell that
/// swims k_v times as fast and turns k_τ times as fast at every field. Each scale is clamped to
/// [0.5, 2] (a filter far from those has diverged, not found the cell). Allocation-free.
model::CellParameters EstimatedCell(const model::CellParameters& nominal, double speed_scale,
                                    double torque_scale) noexcept;

class StateEstimator {
 public:
  static constexpr int kStateSize = 6;
  enum Index { kX = 0, kY = 1, kBody = 2, kPhase = 3, kSpeedScale = 4, kTorqueScale = 5 };
  using State = Eigen::Matrix<double, kStateSize, 1>;
  using Covariance = Eigen::Matrix<double, kStateSize, kStateSize>;

  struct Options {
    /// Phase hypotheses M (≥ 1; 1 with no sway). Default 8: σ_θ = 22.5° each.
    int phase_hypotheses = 8;
    /// Process noise densities (σ² per second): position [m²/s], body angle [rad²/s], phase
    /// [rad²/s], scales [1/s]. Defaults cover the reference condition's unmodelled effects
    /// (the mismatched shape, a spread of ω up to 10 %).
    double position_process = 1e-11;
    double angle_process = 2e-3;
    double phase_process = 2e-3;
    double scale_process = 1e-4;
    /// Initial standard deviation of k_v. Default 0.1: the reference condition's ±10 % mismatch
    /// of β, f0n, 2L and 2R gives the drawn cells' speed ratio a standard deviation of 0.08–0.10
    /// wherever the field is less than 60° off the axis (more only near 90°, where F is small).
    double speed_scale_sigma = 0.1;
    /// Initial standard deviation of k_τ. Default 0.1. The same mismatch gives the drawn cells'
    /// turn ratio τ/D' (the torque and the rotational drag each depend on L and R) a standard
    /// deviation of 0.21–0.23 at field angles of 10–60°; a prior of 0.22 alone takes no more
    /// obstacle cells through with the re-planner and 0–3.5 points fewer with the tracker, but
    /// it is what makes the re-planner's torque_margin bite (docs/control.md, "The torque
    /// margin").
    double torque_scale_sigma = 0.1;
    /// Standard deviation of the start heading the scenario gives (the prior on φ at the first
    /// frame) [rad]; ≤ 0 switches the prior off. Default 0.1 (≈ ±10° uniform).
    double start_heading_sigma = 0.1;
    /// Step the bank between frames, one tick per Update, instead of all at once when a frame
    /// arrives (default true): the same estimate, bit for bit, and a frame's tick left only
    /// the correction.
    bool step_between_frames = true;
    /// Throws std::invalid_argument naming the option when invalid.
    void Validate() const;
  };

  StateEstimator() = default;
  /// Sizes the buffers for the context's loop and camera; may allocate; throws
  /// std::invalid_argument on a bad context or options.
  void Reset(const ControlContext& context, const Options& options);
  void Reset(const ControlContext& context) { Reset(context, Options{}); }

  /// Takes the tick's measurement and returns the estimate at measurement.time (now).
  /// Allocation-free, exception-free.
  const StateEstimate& Update(const Measurement& measurement) noexcept;
  /// Records the field the controller applies from now until the next tick [V/m]: call once
  /// per tick, after Update.
  void Applied(const FieldVector& field) noexcept;

  [[nodiscard]] const StateEstimate& estimate() const { return estimate_; }
  [[nodiscard]] const Options& options() const { return options_; }

  /// ṡ = f(s, E_c, t) and, when `jacobian` is not null, ∂f/∂s: the model above (public for the
  /// finite-difference test).
  [[nodiscard]] State Derivative(const State& s, const FieldVector& acting, double t,
                                 Covariance* jacobian) const;

 private:
  struct Filter {
    State mean = State::Zero();
    Covariance covariance = Covariance::Zero();
    double log_likelihood = 0.0;
  };
  void StepMean(State& s, FieldVector& acting, long tick) const;
  void StepFilter(Filter& f, FieldVector& acting, long tick) const;
  void AdvanceBank(long to_tick);
  void Correct(const Measurement& m);
  void StartBank(const Measurement& m);
  [[nodiscard]] FieldVector FieldAtTick(long tick) const;
  void Publish(long now_tick);

  Options options_;
  const model::Scenario* scenario_ = nullptr;
  std::optional<model::OverdampedDynamics> dynamics_;
  bool sway_ = false;
  double omega_ = 0.0, slope_ = 0.0;
  double period_ = 1e-3, lag_ = 0.0;
  Eigen::Vector3d measurement_variance_ = Eigen::Vector3d::Zero();
  std::vector<Filter> bank_;
  long bank_tick_ = 0;
  long ahead_margin_ = 0;  // between frames the bank stays more than this many ticks behind now
  FieldVector bank_acting_ = FieldVector::Zero();
  bool started_ = false;
  double last_frame_time_ = -1.0;
  // Applied fields by tick, a ring buffer.
  std::vector<FieldVector> applied_;
  long applied_count_ = 0;  // ticks recorded
  FieldVector before_start_ = FieldVector::Zero();
  // The prediction to now.
  std::size_t best_ = 0;
  State now_mean_ = State::Zero();
  FieldVector now_acting_ = FieldVector::Zero();
  long now_tick_ = 0;
  StateEstimate estimate_;
};

}  // namespace galvaplan::control
