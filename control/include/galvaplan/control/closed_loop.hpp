// Closed-loop Monte Carlo: many cells of the scenario's plant (model/plant.hpp), each steered by
// its own instance of a controller, on all cores.
//
// One cell, tick by tick (Δ = 1 / actuator_hz):
//   m ← the newest camera frame delivered by t_k (Measurement::valid false before the first)
//   E ← controller.Update(m)            (timed: update_time_us)
//   the plant applies E within the electrodes' limits, steps the cell to t_{k+1}, judges it
// until the plant decides (every waypoint reached in order: success; an obstacle touched or the
// chamber left: failure) or one of
//   - timeout: the deadline passed (the scenario's max_duration_s, else DefaultTimeout) with
//     the controller still at work; a success judged after the deadline is a timeout too;
//   - missed_waypoint: the controller declared its job done (Finished(): an open-loop schedule
//     played out, the last waypoint seen reached) and the judge did not see the rest reached
//     within kFinishGrace (plus its own delay, plant.hpp) after that.
//
// Cell i is DrawPlantCell(scenario, seed, i): its perturbations, its camera noise and hence its
// whole run depend on the seed and i only. The statistics are integer counts and histograms
// (merged in any order to the same result) and the per-cell records are handed to on_cell in
// cell order, so a run's outputs are the same bytes on any number of threads. Only the
// Update-time figures and the wall time are measurements of the machine. Memory does not grow
// with the number of cells: cells are simulated in a window of a few per thread, and only the
// records of that window (with their trajectories, when asked) are held.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "galvaplan/control/controller.hpp"
#include "galvaplan/model/plant.hpp"
#include "galvaplan/model/scenario.hpp"

namespace galvaplan::control {

/// After a controller says it is done, the cell has this long [s] to be seen reaching the rest.
inline constexpr double kFinishGrace = 0.5;

/// The deadline when a scenario has no max_duration_s [s]: 10 s plus four times the time the
/// nominal cell needs, swimming at its regular speed v0, to follow the polyline from the start
/// through the waypoints.
double DefaultTimeout(const model::Scenario& scenario);

/// What a controller is told of the scenario's plant (its loop, camera, sway and lag, the
/// scenario's start field as the initial field): the context RunClosedLoop Resets each cell's
/// controller with, and what a program that steps a Plant itself gives its controller.
ControlContext PlantContext(const model::Scenario& scenario);

/// What a controller of `plant` knows at the plant's current tick: the loop's time and the
/// newest frame the camera has delivered (Measurement::valid false before the first).
Measurement PlantMeasurement(const model::Plant& plant);

/// The Wilson score interval of `successes` out of `trials` at z = 1.96 (95 %): [low, high].
std::array<double, 2> WilsonInterval(long successes, long trials);

enum class Outcome { kSucceeded, kMissedWaypoint, kCollision, kChamber, kTimeout };
/// "succeeded", "missed_waypoint", "collision", "chamber", "timeout".
const char* OutcomeName(Outcome outcome);

/// One tick of a cell's run: the true state and the field applied over the tick.
struct TrajectoryRow {
  double time;        ///< t_k [s]
  double x, y;        ///< the true centre [m]
  double body_angle;  ///< the true body axis b [rad] (unwrapped)
  double ex, ey;      ///< the applied field [V/m]
};

struct CellRecord {
  int index = 0;
  model::PlantCell cell;  ///< what the plant drew for it
  Outcome outcome = Outcome::kTimeout;
  double time = 0.0;  ///< success: when the last waypoint was reached; else when it failed [s]
  std::size_t waypoints_reached = 0;
  long clipped_ticks = 0;
  long ticks = 0;
  /// Every trajectory_stride-th tick (empty when trajectory_stride is 0).
  std::vector<TrajectoryRow> trajectory;
};

struct ClosedLoopOptions {
  int cells = 200;         ///< ≥ 1
  std::uint64_t seed = 1;  ///< the run's seed
  /// The run's cell i is the seed's cell first_cell + i (its draws, CellRecord::index), so one
  /// cell of a large run can be run again alone. In [0, 1e9]; default 0.
  int first_cell = 0;
  int threads = 0;  ///< worker threads; 0 = all cores
  /// The deadline [s]; empty: the scenario's max_duration_s, else DefaultTimeout(scenario).
  std::optional<double> timeout;
  /// Record every n-th tick of every cell in CellRecord::trajectory; 0 records none.
  int trajectory_stride = 0;
  /// The field applied before t = 0 [V/m]; empty: the scenario's start field, and without one a
  /// free start (ControlContext).
  std::optional<FieldVector> initial_field;
  /// Called once per cell, in cell order, on the calling thread.
  std::function<void(const CellRecord&)> on_cell;
  /// Called on the calling thread as cells complete: (done, total).
  std::function<void(int, int)> progress;

  /// Throws std::invalid_argument naming the option when invalid.
  void Validate() const;
};

struct ClosedLoopSummary {
  std::string controller;  ///< the controller's name()
  int cells = 0;
  int succeeded = 0;
  double success_fraction = 0.0;
  std::array<double, 2> success_ci95{0.0, 0.0};  ///< Wilson
  int missed_waypoint = 0, collision = 0, chamber = 0, timeout = 0;
  /// Over the successful cells [s] (0 when none): median, 90th percentile, largest. Quantiles
  /// are read from a histogram of kCompletionBin-wide bins (the bin's midpoint).
  double completion_median = 0.0, completion_p90 = 0.0, completion_max = 0.0;
  static constexpr double kCompletionBin = 1.0e-4;
  double deadline = 0.0;   ///< the timeout used [s]
  long clipped_ticks = 0;  ///< over all cells
  long ticks = 0;          ///< over all cells
  /// Wall time of one Update [µs], from a histogram of 1.1 % wide bins.
  double update_p50_us = 0.0, update_p99_us = 0.0;
  double wall_time = 0.0;  ///< of the whole run [s]
  /// What the controllers counted of their own work, over all cells (Controller::Tally): the
  /// counts are the seed's (the same on any number of threads), the solve times the machine's.
  ControllerTally tally;

  [[nodiscard]] std::string BriefReport() const;
  [[nodiscard]] std::string FullReport() const;
};

/// Makes a fresh controller; called once per worker thread.
using ControllerFactory = std::function<std::unique_ptr<Controller>()>;

/// Runs options.cells cells of scenario.plant, each under a controller made by `factory`.
/// Throws model::ScenarioError for an invalid scenario, std::invalid_argument for invalid
/// options, and whatever a controller's Reset throws.
ClosedLoopSummary RunClosedLoop(const model::Scenario& scenario, const ControllerFactory& factory,
                                const ClosedLoopOptions& options);

}  // namespace galvaplan::control
