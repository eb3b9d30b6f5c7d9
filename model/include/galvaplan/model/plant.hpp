// The closed-loop plant: one cell in the dish, seen by a camera and steered by electrodes — the
// world a controller is judged in (`galvaplan track`, control/closed_loop.hpp).
//
// The cell. The full 6-state model (Eq. 10) of the cell's own parameters, stepped by ETDRK4
// (integrators.hpp) over every actuator period Δ = 1 / actuator_hz, under
//  - the spiral sway and brown noise of Sec. 3.5 (sway.hpp): the cilia act at the body axis
//    b(t) = (φ + φ̄(t)) (1 + N(t)), φ̄(t) = arctan(−ω V_Ȳ sin(ω t + θ)) (V_X̄ = 1), with the cell's
//    own phase θ ~ U[0, 2π) and, optionally, ω and V_Ȳ spread uniformly about their values;
//  - parameter mismatch: β, f0n, 2L and 2R of the scenario's cell each × U[1 − m, 1 + m] (drawn
//    again, in the same stream, until 0 < l < R < L holds);
//  - start error: the centre uniform in a disc of radius start_error about the scenario's start,
//    the heading uniform in ± start_error_deg about its heading, at rest;
//  - a response lag: the field the cell acts on, E_c, follows the applied one, E_a, through
//    Ė_c = (E_a − E_c) / τ (exact within a period, where E_a is held); τ = 0: E_c = E_a.
//
// The electrodes. At every tick k (t_k = kΔ) the controller's command is applied and held for Δ,
// never beyond E_max nor faster than the scenario's rate limit: the applied field moves toward
// the command by at most max_rate·Δ, then is projected onto |E| ≤ E_max (which keeps the step
// within the rate limit, the disc being convex). The first command of a free start (no field
// before t = 0, the convention of plans) is applied whole, within E_max. A tick where the applied
// field differs from the command is counted as clipped; a non-finite command holds the field and is
// clipped too.
//
// The camera. Frame j is taken at the first tick at or after j / camera_hz and reaches the
// controller camera_latency later (at the first tick at or after that); it sees the centre and
// the body axis b — the heading with the sway in it, head and tail told apart — each with
// Gaussian noise (position_noise per axis, angle_noise on b, wrapped to (−π, π]).
//
// The judge (route_judge.hpp). The path of the centre, sampled at every tick, must never touch
// an obstacle nor leave the chamber, and must reach the waypoints in order. A heading window is
// judged on the direction of travel: the direction of the centre's displacement over one sway
// period T = 2π / ω centred on the moment, pos(t + T/2) − pos(t − T/2) (from t = 0 at the
// start). Over a whole period the sway's side-to-side motion cancels, so this is the direction
// of the sway's mean axis when the cell sways freely, and the body axis when a controller holds
// the axis straight. The waypoints are then judged T/2 behind the cell (the plant runs on until
// the judge has seen the window); without a heading window, or without sway (the direction of
// travel is then the body axis), there is no delay. An obstacle touched or the chamber left
// fails the run when the judge reaches that moment with a waypoint still to reach: a cell that
// completed the route and then swam into a wall, within T/2, succeeded, as it does without
// the delay.
//
// Every random number of a cell comes from its own streams, StreamSeed(StreamSeed(seed, index),
// k) for the sway (k = 1), the mismatch (2), the start (3), the noise path (4) and the camera
// (5): a cell is the same whatever the thread that simulates it and whichever perturbations are
// switched off. After construction, Reset and Step allocate nothing.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <random>
#include <vector>

#include "galvaplan/model/cell_parameters.hpp"
#include "galvaplan/model/dynamics.hpp"
#include "galvaplan/model/route_judge.hpp"
#include "galvaplan/model/scenario.hpp"
#include "galvaplan/model/sway.hpp"

namespace galvaplan::model {

/// One cell of a closed-loop run: what the plant draws for it.
struct PlantCell {
  CellParameters cell;             ///< its parameters (the scenario's, mismatched)
  bool sway = true;                ///< whether its axis sways (the spiral term)
  SwayParameters sway_parameters;  ///< its spiral (phase, ω, amplitude) and noise magnitude
  std::uint64_t noise_seed = 0;    ///< the brown noise path
  std::uint64_t camera_seed = 0;   ///< the camera's noise
  Pose start;                      ///< where it really starts, at rest
};

/// Draws cell `index` of a run with `seed` (see the streams above). Throws ScenarioError
/// ("plant.mismatch_fraction: ...") when no valid cell can be drawn.
PlantCell DrawPlantCell(const Scenario& scenario, std::uint64_t seed, std::uint64_t index);

/// What the camera delivers.
struct CameraFrame {
  double time = 0.0;                                   ///< when it was taken [s]
  Eigen::Vector2d position = Eigen::Vector2d::Zero();  ///< the centre [m], with noise
  double body_angle = 0.0;                             ///< b [rad] in (−π, π], with noise
};

class Plant {
 public:
  enum class Status {
    kRunning,    ///< no waypoint rule decided yet
    kSucceeded,  ///< every waypoint reached in order, nothing touched
    kCollision,  ///< an obstacle touched
    kChamber,    ///< the chamber left
  };

  /// Keeps a reference to `scenario` (its plant options, cell, bounds and route), which must
  /// outlive the plant. `max_time` [s] sizes the noise path: a cell is stepped at most that
  /// long after each Reset (more is a std::logic_error). Throws ScenarioError when the
  /// scenario is invalid.
  Plant(const Scenario& scenario, double max_time);
  ~Plant();  // out of line: Stepper is private
  Plant(const Plant&) = delete;
  Plant& operator=(const Plant&) = delete;

  /// Starts `cell` at t = 0, at rest. With `initial_field` [V/m], that field is applied before
  /// the first tick and the first command is rate-limited from it (a schedule that continues
  /// another one); without, the start is free like a plan's first field: the field is off until
  /// the first non-zero command, which is applied whole (within E_max) — switching the field on
  /// — and the rate limit holds from then on.
  void Reset(const PlantCell& cell, const std::optional<FieldVector>& initial_field = {});
  /// Applies `command` [V/m] for one actuator period (within the electrodes' limits) and steps
  /// the cell, the camera and the judge to the next tick.
  void Step(const FieldVector& command);

  [[nodiscard]] double time() const { return time_; }      ///< t_k [s]
  [[nodiscard]] double period() const { return period_; }  ///< Δ [s]
  [[nodiscard]] long ticks() const { return ticks_; }      ///< k
  /// The newest frame delivered to the controller; null before the first arrives.
  [[nodiscard]] const CameraFrame* latest_frame() const;
  /// The true full state (X, Y, Ẋ, Ẏ, φ, φ̇); φ is the sway's mean axis (the spiral axis).
  [[nodiscard]] const FullDynamics::State& state() const { return state_; }
  /// The true body axis b(t) [rad] (unwrapped, continuous).
  [[nodiscard]] double body_angle() const { return body_angle_; }
  /// The field the electrodes apply now (after the limits) [V/m].
  [[nodiscard]] const FieldVector& applied_field() const { return applied_; }
  /// The field the cell acts on now (after the response lag) [V/m].
  [[nodiscard]] const FieldVector& acting_field() const { return acting_; }
  [[nodiscard]] long clipped_ticks() const { return clipped_; }
  [[nodiscard]] const PlantCell& cell() const { return cell_; }
  [[nodiscard]] const SwayPath& sway() const { return *sway_; }

  [[nodiscard]] Status status() const { return status_; }
  /// When the status stopped being kRunning [s] (the last waypoint's time on success).
  [[nodiscard]] double decided_time() const { return decided_time_; }
  /// How far behind the cell the waypoints are judged [s] (T/2 or 0, see above).
  [[nodiscard]] double judge_delay() const { return delay_ticks_ * period_; }
  [[nodiscard]] const WaypointSequence& waypoints() const { return waypoints_; }
  [[nodiscard]] const PathConstraints& constraints() const { return constraints_; }

 private:
  struct Sample {
    double t, x, y, body;
  };
  struct PendingFrame {
    double deliver_at;
    CameraFrame frame;
  };
  class Stepper;

  void Record();  // judge the sample at time_ and take a frame when one is due

  const Scenario& scenario_;
  double period_;
  double max_time_;
  PlantCell cell_;
  std::unique_ptr<Stepper> stepper_;  // the cell's dynamics and ETDRK4 (rebuilt in place)
  std::unique_ptr<SwayPath> sway_;
  std::mt19937_64 camera_rng_;
  std::normal_distribution<double> normal_;
  FullDynamics::State state_ = FullDynamics::State::Zero();
  double time_ = 0.0, body_angle_ = 0.0;
  double spiral_now_ = 0.0;  // φ̄(time_)
  long ticks_ = 0;
  FieldVector applied_ = FieldVector::Zero(), acting_ = FieldVector::Zero();
  long clipped_ = 0;
  bool free_start_ = false;  // the first non-zero command is applied whole
  // Camera.
  long frames_taken_ = 0;
  std::vector<PendingFrame> pending_;  // ring buffer of frames on their way
  std::size_t pending_head_ = 0, pending_count_ = 0;
  CameraFrame latest_;
  bool has_latest_ = false;
  // Judge.
  WaypointSequence waypoints_;
  PathConstraints constraints_;
  bool judge_headings_ = false;
  long delay_ticks_ = 0;
  std::vector<Sample> history_;  // ring buffer of the last 2·delay + 1 samples
  Status status_ = Status::kRunning;
  Status violation_ = Status::kRunning;  // the first obstacle or wall touched, not yet judged
  double violation_time_ = 0.0;
  double decided_time_ = 0.0;
};

}  // namespace galvaplan::model
