// The controller interface: what a closed-loop controller of a galvanotaxis rig implements.
//
// A rig runs a loop at the electrodes' rate (the paper's at 1 kHz, Sec. 3.8.1): read the newest
// camera measurement, call Update, apply the field it returns, wait for the next tick. Update is
// that loop's real-time path: it allocates nothing, throws nothing and runs in bounded time.
// Everything that may allocate or fail — reading the route, computing gains, building solvers —
// happens in Reset (or, for a re-planning controller, in a background thread).
//
// Conventions (SI, lab frame): positions in m, angles in rad, fields in V/m (E = (Ex, Ey), the
// cell turns toward the field's direction — the cathode), times in s on the loop's clock, which
// starts at 0 when the controller is Reset. The camera sees the body axis b: the cell's heading
// with its spiral sway in it (model/sway.hpp).
//
// Writing your own: derive from Controller, do the set-up in Reset, keep Update to arithmetic on
// members sized in Reset, and run it in the closed-loop simulation (closed_loop.hpp, `galvaplan
// track`) before the rig. docs/control.md walks through one.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "galvaplan/model/dynamics.hpp"
#include "galvaplan/model/scenario.hpp"
#include "galvaplan/model/sway.hpp"

namespace galvaplan::control {

using model::FieldVector;

/// What the controller knows at a tick: the loop's time and the newest camera frame.
struct Measurement {
  double time = 0.0;   ///< now: the tick's time [s]
  bool valid = false;  ///< false until the first frame has arrived (the fields below are unset)
  double frame_time = 0.0;                             ///< when the frame was taken [s], ≤ time
  Eigen::Vector2d position = Eigen::Vector2d::Zero();  ///< the cell's centre [m]
  double body_angle = 0.0;  ///< the body axis b [rad] in (−π, π], head and tail told apart
};

/// What a controller is told when it is Reset: the nominal world and the rig's loop.
struct ControlContext {
  /// The scenario: the nominal cell, the field bounds, the chamber, obstacles and waypoints.
  /// Must outlive the run.
  const model::Scenario* scenario = nullptr;
  double tick_period = 1.0e-3;  ///< time between Update calls [s] (1 / actuator_hz)
  /// The field applied before t = 0 [V/m], when the run continues another one; empty: a free
  /// start (like a plan's first field): the first Update's field is applied whole.
  std::optional<FieldVector> initial_field;
  // What the rig knows of its camera.
  double camera_period = 0.01;   ///< time between frames [s]
  double camera_latency = 0.01;  ///< how late a frame arrives [s]
  double position_noise = 2e-6;  ///< standard deviation per axis [m]
  double angle_noise = 0.0349;   ///< standard deviation of the body angle [rad]
  // What the rig knows of its cell.
  /// The sway of the body axis (ω and amplitudes; the phase is each cell's own and unknown);
  /// empty: the axis does not sway (or the controller is not told).
  std::optional<model::SwayParameters> sway;
  /// First-order lag of the field the cell acts on behind the applied one [s] (0: none).
  double response_lag = 0.0;

  /// Throws std::invalid_argument naming the field when invalid (no scenario, a period ≤ 0, a
  /// non-finite field...).
  void Validate() const;
};

/// What controllers counted of their own work — a re-planner's solves asked for, installed,
/// failed, ... — added up over the cells of a closed-loop run (ClosedLoopSummary::tally,
/// `galvaplan track`'s summary.json). Counts are named; a controller adds the same names in the
/// same order every time, so tallies merged in any order list the same counts in the same order.
struct ControllerTally {
  std::vector<std::pair<std::string, long>> counts;
  /// Wall times of the controllers' background solves: counts per bin of solve_time_bin
  /// seconds, the last bin holding every longer one; empty when nothing was solved.
  std::vector<long> solve_times;
  double solve_time_bin = 0.0;  ///< [s]

  /// Adds n to the count `name` (a name not yet counted goes last).
  void Add(const std::string& name, long n);
  /// Adds a histogram of solve times in bins `bin` seconds wide. Throws std::invalid_argument
  /// when `bin` is not positive or differs from the bins already held.
  void AddSolveTimes(const std::vector<long>& histogram, double bin);
  /// Adds every count and solve time of `other`.
  void Merge(const ControllerTally& other);
  /// The count `name`; 0 when it was never counted.
  [[nodiscard]] long Count(const std::string& name) const;
  /// Solves timed (the histogram's total).
  [[nodiscard]] long Solves() const;
  /// The q-quantile (0 ≤ q ≤ 1) of the solve times [s]: the midpoint of the bin that holds it; 0
  /// when no solve was timed.
  [[nodiscard]] double SolveTimeQuantile(double q) const;
  [[nodiscard]] bool empty() const { return counts.empty() && Solves() == 0; }
};

class Controller {
 public:
  virtual ~Controller() = default;

  /// A short name: "open-loop", "point", ...
  [[nodiscard]] virtual const char* name() const noexcept = 0;
  /// Prepares a run from t = 0: may allocate; throws std::invalid_argument on a bad context.
  virtual void Reset(const ControlContext& context) = 0;
  /// One tick: the field to apply until the next one [V/m]. Allocation-free, exception-free,
  /// bounded in time. The rig (or the plant) applies it within its limits.
  virtual FieldVector Update(const Measurement& measurement) noexcept = 0;
  /// True once the controller considers its job done (an open-loop schedule played out, the
  /// last waypoint seen reached); the closed-loop judge then leaves the cell a short grace.
  [[nodiscard]] virtual bool Finished() const noexcept { return false; }
  /// The closed-loop simulation calls this after every Update, outside Update's timing: the
  /// deterministic stand-in for a background thread (a re-planning controller solves here,
  /// and hands the result to a later Update after its modelled latency). A rig does not call
  /// it; a controller that needs background work there runs its own thread. May allocate;
  /// must not throw.
  virtual void BackgroundWork() noexcept {}
  /// Adds what the controller counted of its own work since its last Reset to `tally` (the
  /// closed-loop simulation calls it after each cell, outside the loop; may allocate). Default:
  /// nothing — a controller without background work has nothing to count.
  virtual void Tally(ControllerTally& tally) const { (void)tally; }
};

}  // namespace galvaplan::control
