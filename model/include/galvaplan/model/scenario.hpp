// A planning scenario: the cell, where it starts, the field it may be given, the chamber and
// obstacles, and the waypoints to visit in order (docs/architecture.md, file formats). SI inside;
// the YAML file is in µm, V/cm and degrees (scenario_reader.hpp reads it).
//
// Validation (Scenario::Validate) is the same for a scenario built in code and one read from a
// file: every problem names its key in the file's terms (e.g. "waypoints[1].radius_um") and
// says what was expected; the reader adds the file name and line.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "galvaplan/model/cell_parameters.hpp"
#include "galvaplan/model/simulation.hpp"
#include "galvaplan/model/sway.hpp"

namespace galvaplan::model {

/// A scenario (or scenario file) that breaks the rules. what() is the full message,
/// e.g. "s.yaml:12: waypoints[0].radius_um: expected a positive number, got -3".
class ScenarioError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct FieldBounds {
  double max_magnitude = 500.0;  ///< E_max [V/m] (5 V/cm)
  double min_magnitude = 50.0;   ///< E_min [V/m] while steering (0.5 V/cm); > 0
  /// Bound on |dE/dt| of the applied field vector [V/m/s] (25 V/cm/s); empty = unlimited
  /// (jumps allowed, the paper's step fields).
  std::optional<double> max_rate = 2500.0;
  /// Fields above 6 V/cm kill cells (Sec. 3.6); allowed only when this is set.
  bool allow_lethal_field = false;
};

struct Chamber {
  double x_min = 0.0, x_max = 0.0, y_min = 0.0, y_max = 0.0;  ///< [m]
  [[nodiscard]] bool Contains(const Eigen::Vector2d& p) const {
    return p.x() >= x_min && p.x() <= x_max && p.y() >= y_min && p.y() <= y_max;
  }
};

/// A disc the cell's centre must stay out of.
struct Obstacle {
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();  ///< [m]
  double radius = 0.0;                               ///< [m]
};

/// Distance from `p` to the segment a–b [m] (a leg against an obstacle's disc).
double SegmentDistance(const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                       const Eigen::Vector2d& p) noexcept;

/// Reached when the centre is within `radius`, and, if `heading` is set, the heading is within
/// `heading_tolerance` of it.
struct Waypoint {
  Eigen::Vector2d position = Eigen::Vector2d::Zero();  ///< [m]
  double radius = 25e-6;                               ///< [m]
  std::optional<double> heading;                       ///< [rad]
  double heading_tolerance = 0.349065850398866;        ///< [rad] (20°)
};

/// One problem of a scenario: the key in the file's terms and what is wrong with it.
struct ScenarioProblem {
  std::string key;
  std::string message;
};

/// The closed-loop world a controller is judged in (`plant:` in the scenario file; see
/// plant.hpp for what each perturbation does). SI; the defaults are the reference condition:
/// the paper's sway with a random phase, brown noise 8e-9, ±10 % mismatch, 10 µm / 10° start
/// error, a 100 Hz camera 10 ms late with 2 µm / 2° noise, electrodes at 1 kHz. A zero turns a
/// perturbation off.
struct PlantOptions {
  bool sway = true;                    ///< the spiral sway of Sec. 3.5 (`sway: paper | none`)
  double sway_angular_velocity = 2.0;  ///< ω [rad/s] (the paper: 2)
  double sway_amplitude = 1.0;         ///< V_Ȳ / V_X̄ (the paper: 1; 63.4° of sway)
  double sway_angular_velocity_spread = 0.0;  ///< ω × U[1 − s, 1 + s] per cell
  double sway_amplitude_spread = 0.0;         ///< V_Ȳ × U[1 − s, 1 + s] per cell
  double noise_magnitude = 8.0e-9;            ///< σ of the brown noise [1/√s] (sway.hpp)
  double mismatch_fraction = 0.1;  ///< β, f0n, 2L, 2R each × U[1 − m, 1 + m] per cell
  double start_error = 10.0e-6;    ///< position uniform in a disc of this radius [m]
  double start_heading_error = 0.174532925199433;  ///< heading uniform in ± this [rad] (10°)
  double response_lag = 0.0;                ///< first-order lag of the field the cell acts on [s]
  double camera_rate = 100.0;               ///< frames per second [Hz]
  double camera_latency = 0.010;            ///< a frame reaches the controller this late [s]
  double position_noise = 2.0e-6;           ///< Gaussian, per axis [m]
  double angle_noise = 0.0349065850398866;  ///< Gaussian, on the body angle [rad] (2°)
  double actuator_rate = 1000.0;            ///< the controller's field is applied this often [Hz]

  /// Every problem, keys as in the file ("plant.camera_hz"); empty when valid.
  [[nodiscard]] std::vector<ScenarioProblem> Problems() const;
  /// Throws ScenarioError with the first problem.
  void Validate() const;
};

enum class Objective { kMinTime, kMinEnergy };

/// "min_time" / "min_energy".
const char* ObjectiveName(Objective objective);

struct Scenario {
  CellParameters cell;  ///< Table 1 unless given
  Pose start;           ///< position [m] and heading [rad]
  FieldBounds field;
  std::optional<Chamber> chamber;
  std::vector<Obstacle> obstacles;
  std::vector<Waypoint> waypoints;  ///< visited in order; at least one
  Objective objective = Objective::kMinTime;
  std::optional<double> max_duration;  ///< bound on the schedule's length [s]
  /// The field applied at the start [V/m] when the schedule continues another one (a re-plan
  /// spliced into a running schedule): the schedule must start with it, so the rate limit holds
  /// across the join. Empty (the default): the first field is free, as when a field is
  /// switched on. When given, E_min ≤ |E| ≤ E_max.
  std::optional<Eigen::Vector2d> start_field;
  /// The spiral sway of the cell's axis (Sec. 3.5, sway.hpp) that a plan accounts for: the
  /// cilia act at φ + φ̄(t), with φ̄ of these ω, V_X̄, V_Ȳ and the phase θ at this scenario's
  /// t = 0 (a controller that has estimated the phase re-plans with it). Planned, verified and
  /// tracked on that swaying model; its brown noise is not planned for (noise_magnitude is
  /// ignored). Empty (the default): the nominal model, no sway. Set in code only; scenario files
  /// do not carry it.
  std::optional<SwayParameters> planned_sway;
  /// The share of the cell's peak turn rate a plan may use: collocation keeps |φ̇| ≤ this ×
  /// max_φ |τ(φ, |E|)| / D' at every node (τ ∝ 1 + β|E|, Eq. 5, so the bound follows the node's
  /// |E|) but a given start_field's own. In (0, 1]; 1 (the default) bounds nothing. A
  /// plan to be tracked leaves the rest to its tracker (TrackingReserve::turn_rate_reserve,
  /// control/tracking.hpp). Set in code only; scenario files do not carry it.
  double turn_rate_fraction = 1.0;
  /// The first-order response lag τ [s] a plan accounts for: the cell acts on E_c, which
  /// follows the schedule's (applied) field E_a through Ė_c = (E_a − E_c) / τ, as in the plant
  /// (plant.hpp). Planned and verified through it; the schedule is the applied field. In
  /// [0, 100] s, as the plant's; 0 (the default): the cell acts on the schedule itself. Set in code
  /// only.
  double planned_response_lag = 0.0;
  /// With a planned_response_lag: the field the cell acts on at the start [V/m] (a re-plan's,
  /// estimated). Empty: start_field when given (the lag settled), else zero (the field off
  /// before a free start). |E| ≤ E_max. Set in code only.
  std::optional<Eigen::Vector2d> start_acting_field;
  PlantOptions plant;  ///< the closed-loop world of `galvaplan track`

  using Problem = ScenarioProblem;
  /// Every problem found (empty when valid).
  [[nodiscard]] std::vector<Problem> Problems() const;
  /// Throws ScenarioError with the first problem ("key: message").
  void Validate() const;
  /// The field the cell acts on at t = 0 [V/m] (start_acting_field, else start_field, else 0).
  [[nodiscard]] Eigen::Vector2d StartActingField() const;
};

}  // namespace galvaplan::model
