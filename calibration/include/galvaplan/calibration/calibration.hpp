// Calibration: the cell's parameters that make the model match tracked trajectories.
//
// The model. Each track k is simulated from its own initial pose (X0_k, Y0_k, φ0_k) — nuisance
// parameters, fitted with the cell's — under the fields it records (each held from its sample
// to the next), on the overdamped model (dynamics.hpp; Eqs. 5, 6, 8, 9 with inertia dropped):
//   Ẋ = F cos φ / D,  Ẏ = F sin φ / D,  φ̇ = τ / D',   D = 6πμR,  D' = δπμL³,
// F and τ from the Ludloff closed form (ludloff_forces.hpp) at f0n(1 + β|E_c|), and, with a
// response lag τ_r, the field the cell acts on E_c ← E_a + (E_c − E_a) e^(−h/τ_r) (E_c starts at
// the first sample's field). The midpoint rule with sub-steps of at most `max_step` (1 ms; its
// error, ~1e-4 of the path, is far below a tracker's noise). With the sway (TrackModel::sway) the
// forces act at the body axis b = φ + arctan(−ω V_Ȳ sin(ω t + θ)) (Sec. 3.5, V_X̄ = 1), the
// measured angle is compared with b, and each track's phase θ joins its pose.
//
// The objective. With σ_p and σ_a the tracker's noise (position per axis, angle), the scaled
// residuals at every sample i of every track are
//   r = ((X̂_i − X_i)/σ_p, (Ŷ_i − Y_i)/σ_p, wrap(φ̂_i − φ_i)/σ_a)   (the angle when measured),
// and the cost is ½ Σ ρ(r²) with ρ the loss: squared (ρ(s) = s), Huber (s for s ≤ c², else
// 2c√s − c²) or soft-L1 (2c²(√(1 + s/c²) − 1)), c = loss_scale (in σ), so a tracker's glitch
// costs linearly instead of quadratically.
//
// The gradient is exact: the simulation runs in forward-mode automatic differentiation
// (Eigen's AutoDiffScalar, the derivatives with respect to the fitted cell parameters and the
// track's pose carried through every midpoint step: the forward sensitivities of the discrete
// model), so ∂cost/∂θ = Σ ρ'(r²) r ∂r/∂θ. NLopt minimizes it over θ scaled to O(1) (cell
// parameters by their initial values, positions by 10 µm), within bounds: every cell parameter
// in [0.2, 5] × its initial value (β ≥ 0, a lag in [0, 2] s), and the shape kept valid
// (0 < l < R < L: a step outside is rejected as infinitely costly). Algorithms: LD_LBFGS
// (default), LD_SLSQP, LD_MMA with the gradient; LN_BOBYQA without. When a track has no
// measured angle its initial heading is chosen by a multistart: `heading_starts` headings
// around the direction of its first 20 µm, the cheapest at the initial parameters kept.
//
// What it reports. The fitted values; standard errors from the Gauss–Newton covariance
// s² (JᵀJ)⁻¹ of the squared residuals at the optimum (J = ∂r/∂θ over every parameter, nuisance
// included; s² = Σr² / (m − n), so a misstated noise does not make them dishonest); the
// correlation matrix of the cell parameters; warnings when the data cannot separate
// parameters — β and f0n enter only through f0n(1 + β|E|), so with a single field magnitude
// (zero included) in every track they are one parameter; any pair correlated beyond
// `correlation_warning`; a singular JᵀJ — ; the RMS position residual per track; evaluations;
// time; NLopt's status.
#pragma once

#include <Eigen/Core>
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "galvaplan/calibration/track.hpp"
#include "galvaplan/model/cell_parameters.hpp"

namespace galvaplan::calibration {

enum class Parameter {
  kBeta,
  kF0n,
  kDelta,
  kLength,
  kWidth,
  kBoundaryOffset,
  kResponseLag,
  kSwayFrequency,
  kSwayAmplitude
};
/// "beta_m_per_V", "f0n_N_per_m", "delta", "length_um", "width_um", "boundary_offset_um",
/// "response_lag_ms", "sway_omega_rad_per_s", "sway_amplitude" (the scenario schema's keys, of
/// its cell: and plant: blocks).
const char* ParameterName(Parameter p);
/// The parameter of that name, or empty.
std::optional<Parameter> ParameterFromName(const std::string& name);

/// What the simulated track is made of beyond the cell: the field's response lag and the sway.
struct TrackModel {
  double response_lag = 0.0;  ///< τ_r [s]: fixed, or the initial value when fitted
  /// Model the spiral sway of Sec. 3.5 (the cilia act at b = φ + arctan(−ω V_Ȳ sin(ω t + θ)),
  /// V_X̄ = 1; the measured angle is b); each track then has its phase θ as a fourth nuisance
  /// parameter, found by a multistart.
  bool sway = false;
  double sway_angular_velocity = 2.0;  ///< ω [rad/s] (the paper: 2): fixed or initial
  double sway_amplitude = 1.0;         ///< V_Ȳ / V_X̄ (the paper: 1): fixed or initial
  double max_step = 1e-3;              ///< midpoint sub-step bound [s]
};

/// A track's initial pose and, with the sway, its phase.
struct TrackPose {
  double x0 = 0.0, y0 = 0.0;  ///< [m]
  double heading0 = 0.0;      ///< the sway's mean axis φ0 [rad]
  double sway_phase = 0.0;    ///< θ [rad]
};

struct CalibrationOptions {
  /// What to fit (at least one, no repeats). Default: β, f0n, δ (Table 1's estimates).
  std::vector<Parameter> fit = {Parameter::kBeta, Parameter::kF0n, Parameter::kDelta};
  enum class Algorithm { kLbfgs, kSlsqp, kMma, kBobyqa };
  Algorithm algorithm = Algorithm::kLbfgs;
  enum class Loss { kSquared, kHuber, kSoftL1 };
  Loss loss = Loss::kSquared;
  double loss_scale = 3.0;                  ///< c, in units of σ
  double position_noise = 2e-6;             ///< σ_p [m]
  double angle_noise = 0.0349065850398866;  ///< σ_a [rad] (2°)
  /// The lag and the sway: fixed values, or the initial ones when fitted.
  TrackModel track_model;
  int heading_starts = 8;  ///< multistart headings for a track without angles
  int phase_starts = 8;    ///< multistart sway phases per track (with the sway)
  int max_evaluations = 3000;
  double relative_tolerance = 1e-10;  ///< on the cost and on θ
  double correlation_warning = 0.99;
  int threads =
      0;  ///< tracks simulated in parallel; 0 = all cores (the result does not depend on it)

  /// Empty when valid; else a message naming the option.
  [[nodiscard]] std::string ValidationError() const;
};

/// "lbfgs", "slsqp", "mma", "bobyqa".
const char* AlgorithmName(CalibrationOptions::Algorithm a);
/// The algorithm of that name ("lbfgs", "slsqp", "mma", "bobyqa"), or empty.
std::optional<CalibrationOptions::Algorithm> AlgorithmFromName(const std::string& name);
/// The loss of that name ("squared", "huber", "soft-l1"), or empty.
std::optional<CalibrationOptions::Loss> LossFromName(const std::string& name);

struct CalibrationSummary {
  enum class Termination {
    kConverged,     ///< NLopt reached a tolerance
    kNotConverged,  ///< evaluation limit, or stopped by round-off
    kFailure,       ///< NLopt failed (invalid arguments, out of memory, ...)
  };
  Termination termination = Termination::kFailure;
  std::string message;
  std::string status;  ///< NLopt's result name ("NLOPT_FTOL_REACHED", ...)
  std::string algorithm;

  struct Fitted {
    std::string name;        ///< ParameterName (SI units inside: see value)
    double value = 0.0;      ///< SI (m/V, N/m, -, m, m, m, s)
    double std_error = 0.0;  ///< SI; NaN when JᵀJ is singular
    double initial = 0.0;
  };
  std::vector<Fitted> parameters;
  Eigen::MatrixXd correlation;  ///< of `parameters`, in their order
  struct TrackResult {
    std::string name;
    TrackPose pose;                      ///< the fitted initial pose
    double rms_position_residual = 0.0;  ///< [m], per axis
    std::size_t samples = 0;
  };
  std::vector<TrackResult> tracks;
  std::vector<std::string> warnings;
  model::CellParameters cell;  ///< the initial cell with the fitted values
  TrackModel track_model;      ///< the fitted (or fixed) lag and sway
  double initial_cost = 0.0, final_cost = 0.0;
  int evaluations = 0;
  double solve_time = 0.0;  ///< [s]

  [[nodiscard]] bool IsConverged() const { return termination == Termination::kConverged; }
  [[nodiscard]] std::string BriefReport() const;
  [[nodiscard]] std::string FullReport() const;
};

/// Simulates `track`'s fields on the overdamped model of `cell` from `pose` (the same model the
/// fit uses): the positions and headings at the track's sample times.
struct SimulatedTrack {
  std::vector<Eigen::Vector2d> position;
  std::vector<double> heading;
};
/// The heading is the body axis b (with the sway when modelled).
SimulatedTrack SimulateTrack(const Track& track, const model::CellParameters& cell,
                             const TrackPose& pose, const TrackModel& track_model = {});

/// The objective above at the cell `cell` (with options.track_model's lag and sway) and the tracks'
/// poses; with `gradient`, its gradient with respect to options.fit (in SI units, in that order)
/// and then each track's pose (x0, y0, heading0, and the phase with the sway). Throws like
/// Calibrate.
double CalibrationObjective(const std::vector<Track>& tracks, const model::CellParameters& cell,
                            const std::vector<TrackPose>& poses, const CalibrationOptions& options,
                            Eigen::VectorXd* gradient = nullptr);

/// Fits options.fit (and every track's initial pose) to `tracks`, starting from `initial`.
/// Throws std::invalid_argument for invalid options, no tracks, or an invalid initial cell, and
/// TrackError for an invalid track; every solver outcome is a status.
CalibrationSummary Calibrate(const std::vector<Track>& tracks, const model::CellParameters& initial,
                             const CalibrationOptions& options);

}  // namespace galvaplan::calibration
