// Verification of a field schedule against a scenario by forward simulation of the full model.
//
// The schedule is simulated with the full 6-state model (Eq. 10) from the scenario's start, at
// rest (or, when the scenario has a start field, already swimming under it), for the schedule's
// length (or max_duration_s when the schedule is a single row); with the scenario's planned_sway,
// the cilia act at the swayed axis φ + φ̄(t) (Sec. 3.5, noise-free); with its
// planned_response_lag the cell acts on the schedule's field through that lag
// (ActingFieldSchedule, from the scenario's StartActingField). Then:
//
//  - Waypoints, in order (route_judge.hpp): waypoint k is reached at the first time after
//    waypoint k−1 was reached at which the centre is within its radius (and the heading within
//    its window, when given). Reported: reached, the time, the closest approach and the miss
//    (closest approach minus the radius, 0 when reached); after the first waypoint missed, the
//    later ones are reported as not attempted.
//  - The path: sampled every `sample_interval` (1 ms) from integrator steps of at most that
//    length; consecutive samples are joined by chords. Between 1 ms samples a cell moves
//    ≤ 1.7 µm and turns ≤ 3 rad/s × 1 ms, so the chord is within κd²/8 ≈ 3 nm of the path:
//    obstacles are checked against every chord (segment–disc distance), the chamber at every
//    sample (a convex box contains a chord whose ends it contains).
//  - The schedule itself, exactly on its piecewise-linear rows: |E| ≤ E_max everywhere;
//    E_min ≤ |E| wherever the field is on (|E| > 0; a field exactly off is the regular state);
//    the rate |ΔE|/Δt between rows ≤ max_rate (a jump violates any finite limit; with a start
//    field, a first row that is not that field is a jump at t = 0); the length ≤ max_duration_s.
//  - Optionally, a Monte-Carlo run under the sway and noise of Sec. 3.5, each cell with its own
//    spiral phase: the fraction of cells that reach every waypoint in order without touching an
//    obstacle or leaving the chamber (reported; it does not decide `passed`). The cells' paths
//    are judged as they finish and not kept. For cells that are also mismatched, start off the
//    pose, are seen by a camera and steered by feedback, see plant.hpp and `galvaplan track`.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "galvaplan/model/field_schedule.hpp"
#include "galvaplan/model/integrators.hpp"
#include "galvaplan/model/route_judge.hpp"
#include "galvaplan/model/scenario.hpp"
#include "galvaplan/model/sway.hpp"

namespace galvaplan::model {

struct VerificationOptions {
  double sample_interval = 1.0e-3;  ///< [s] path samples (and the largest integrator step)
  int monte_carlo_cells = 0;        ///< 0: no Monte-Carlo run
  std::uint64_t seed = 1;           ///< seed of the Monte-Carlo run
  int threads = 0;                  ///< Monte-Carlo worker threads; 0 = all cores
  SwayParameters sway;              ///< sway and noise of the Monte-Carlo cells
  void Validate() const;            ///< throws std::invalid_argument naming the option
};

struct Violation {
  enum class Kind { kFieldAboveMax, kFieldBelowMin, kRate, kDuration, kChamber, kObstacle };
  Kind kind;
  double time = 0.0;    ///< where it occurs first [s]
  double value = 0.0;   ///< the offending value (SI; +inf for a jump's rate)
  double limit = 0.0;   ///< the bound it breaks (SI)
  std::string message;  ///< one line, in file units, saying what and how to fix or lift it
};

struct VerificationReport {
  bool passed = false;  ///< every waypoint reached in order and no violation
  std::vector<WaypointResult> waypoints;
  std::vector<Violation> violations;
  double duration = 0.0;           ///< simulated time [s]
  double max_field = 0.0;          ///< largest |E| of the schedule [V/m]
  double peak_rate = 0.0;          ///< largest |ΔE|/Δt between rows [V/m/s]; +inf for a jump
  double peak_rate_time = 0.0;     ///< where it occurs [s]
  std::optional<double> max_rate;  ///< the scenario's limit [V/m/s]; empty = unlimited
  double max_miss = 0.0;           ///< largest miss over the waypoints [m]
  /// The path's samples: every one for schedules of up to ~200 s; longer ones are judged in
  /// 60 s segments as they are simulated (memory does not grow with the schedule) and only
  /// every k-th sample is kept here (at most ~2e5, the last included).
  SimulationResult<FullDynamics::State> trajectory;
  std::optional<double> monte_carlo_success;  ///< fraction of noisy cells reaching all
  int monte_carlo_cells = 0;

  /// One line: "verification passed: 5/5 waypoints, no violations" or what failed.
  [[nodiscard]] std::string BriefReport() const;
  /// Per-waypoint lines and every violation, in file units.
  [[nodiscard]] std::string FullReport() const;
};

/// The full state verification starts from: the scenario's start at rest, or, with a start
/// field, already swimming under it (the overdamped velocities).
FullDynamics::State InitialFullState(const Scenario& scenario);

/// The noise-free spiral of the scenario's planned_sway from scenario time `from` on, for
/// `duration` seconds (its t = 0 is `from`); the no-sway path when it has none.
SwayPath PlannedSwayPath(const Scenario& scenario, double from, double duration);

/// The field the cell acts on under `schedule` (the applied field) through a first-order lag
/// τ > 0, Ė_c = (E_a − E_c) / τ from E_c(0) = `start` (Scenario::StartActingField): rows at every
/// row of `schedule` before `until` and at most `step` apart up to `until` (the last field held
/// beyond the schedule's end), each exact for the applied field linear between rows (first-order
/// hold).
/// Between its rows the acting field is then within step² |Ë_c| / 8 of linear.
FieldSchedule ActingFieldSchedule(const FieldSchedule& schedule, double tau,
                                  const FieldVector& start, double step, double until);

/// Throws ScenarioError if the scenario is invalid, std::invalid_argument on bad options.
VerificationReport VerifySchedule(const Scenario& scenario, const FieldSchedule& schedule,
                                  const VerificationOptions& options = {});

/// Largest |ΔE|/Δt between consecutive rows [V/m/s] (+inf at a jump) and where it occurs (the
/// start of the pair). 0 for a schedule of one row.
struct RatePeak {
  double rate = 0.0;
  double time = 0.0;
};
RatePeak PeakRate(const FieldSchedule& schedule);

}  // namespace galvaplan::model
