// Kinodynamic planning of a field schedule with OMPL's control-based planners (OMPL 1.5).
//
// The planning state is s = (X, Y, φ, Ex, Ey): the overdamped model's pose and the applied field,
// which is part of the state because its rate is bounded (field.max_rate_V_per_cm_per_s). A
// control is a target field U with E_min' ≤ |U| ≤ E_max; the propagator ramps the field from its
// present value straight toward U at the rate limit ρ and then holds it:
//   E(t) = E₀ + min(t, t_r) ρ (U − E₀)/|U − E₀|,   t_r = |U − E₀| / ρ         (t_r = 0: unlimited)
// and advances the pose by the model's own integrator under that field
//   Ẋ = F(φ − ψ, |E|) cos φ / D,  Ẏ = F sin φ / D,  φ̇ = τ(φ − ψ, |E|) / D'      (Sec. 2.5)
// (model::OverdampedStepper, Dormand–Prince 5, the field linear inside every substep). The
// schedule written is that ramped field: piecewise linear, its rate ≤ ρ by construction.
//
// Validity of a state, checked after every propagation step h:
//   - the centre inside the chamber shrunk by m and outside every obstacle grown by m, with
//     m = clearance + v_max h / 2 (v_max the fastest the cell swims at E_max): any point of the
//     path between two checked states lies within v_max h / 2 of one of them, so no step cuts
//     a corner;
//   - |E| ≥ E_min' = √(E_min² + (ρ h / 2)²): every chord of the ramp between checked states is
//     then at least E_min from the origin, so |E| ≥ E_min holds along the whole linear schedule.
// Goals: waypoint k's disc, shrunk by waypoint_margin (and its heading window, when given).
// Legs: planned one after another, each from the state (pose and field) where the previous one
// ended; the first leg may start with any field (t = 0 is free), so it starts from
// `initial_field_directions` start states at E_max. docs/planning.md gives the choices and
// measurements behind the defaults.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "galvaplan/model/field_schedule.hpp"
#include "galvaplan/model/scenario.hpp"
#include "galvaplan/model/verification.hpp"

namespace galvaplan::planners {

class KinodynamicPlanner {
 public:
  struct Options {
    /// OMPL's control-based planner. RRT (with intermediate states and the steering sampler
    /// below) is the default: fastest to a first solution on every example (docs/performance.md).
    enum class Algorithm { kRRT, kKPIECE1, kSST, kEST, kPDST };
    Algorithm algorithm = Algorithm::kRRT;
    /// What a control is. kTargetField (the default): a target field that the propagator ramps
    /// toward at the rate limit, then holds. kFieldRate: the rate dE/dt itself (|U| ≤ ρ), held
    /// for the control's duration. Measured (docs/planning.md): the target field solves every
    /// example faster; a rate control spends most samples driving |E| out of its bounds.
    /// With an unlimited rate only kTargetField makes sense (it is used).
    enum class ControlMode { kTargetField, kFieldRate };
    ControlMode control = ControlMode::kTargetField;
    /// Seed of every random choice; the same seed gives the same schedule.
    std::uint64_t seed = 1;
    /// Wall-clock budget for all legs together [s]; a leg not solved by then is a failure. An
    /// outer cap: the work budget below binds first on any machine this is tuned for, so the
    /// same seed gives the same schedule whatever the load.
    double time_limit = 10.0;
    /// Work budget of a leg: planner iterations (one sample, one extension each), counted, so
    /// a leg's outcome does not depend on the machine's speed or load. 0: none (only the time
    /// limit, as with improve_until_time_limit).
    long max_iterations_per_leg = 4000;
    /// OMPL's propagation step h [s]: validity and goals are checked at every step. 10 ms: a
    /// cell moves ≤ 17 µm and the field ≤ ρh = 0.25 V/cm (at 25 V/cm/s) between checks.
    double propagation_step = 0.01;
    /// Control durations, in propagation steps: [1, 150] = up to 1.5 s, a U-turn (a cell
    /// near a waypoint but heading away needs a loop of ~290 µm radius to reach it).
    unsigned min_control_steps = 1;
    unsigned max_control_steps = 150;
    /// Candidate controls the steering sampler (RRT, EST) tries per extension; the first points
    /// the field at the target, the others are random.
    unsigned steering_candidates = 8;
    /// Fraction of extensions aimed at a goal sample (OMPL's goal bias).
    double goal_bias = 0.1;
    /// Start states of the first leg: the field at E_max in this many directions (≥ 1).
    unsigned initial_field_directions = 16;
    /// Waypoint discs (and heading windows) are shrunk by this fraction for the planner, so the
    /// full model (which lags the overdamped one by ≲ 0.5 µm) still reaches them.
    double waypoint_margin = 0.2;
    /// Clearance kept from obstacles and the chamber walls, on top of v_max h / 2 [m].
    double clearance = 5e-6;
    /// For SST: keep improving each leg until its share of time_limit is spent instead of
    /// stopping at the first solution (then the result depends on the machine's speed).
    bool improve_until_time_limit = false;
    /// Print OMPL's log messages (off by default).
    bool verbose = false;

    /// Empty when valid; else a message naming the option.
    [[nodiscard]] std::string ValidationError() const;
    /// Throws std::invalid_argument with ValidationError() when invalid.
    void Validate() const;
  };

  struct Summary {
    enum class Termination {
      kSuccess,              ///< every leg solved and the schedule passed verification
      kVerificationFailed,   ///< every leg solved, but the full model misses a waypoint or bound
      kTimeLimit,            ///< a leg had no exact solution when time_limit ran out
      kDurationExceeded,     ///< the schedule is longer than the scenario's max_duration_s
      kInvalidStart,         ///< the start (or a leg's start) is not a valid planning state
      kUnreachableWaypoint,  ///< a waypoint's (shrunk) disc lies wholly within the margins
    };
    Termination termination = Termination::kTimeLimit;
    std::string message;
    Options::Algorithm algorithm = Options::Algorithm::kRRT;
    std::uint64_t seed = 0;
    int legs_solved = 0;  ///< of the last attempt
    int legs = 0;
    /// Attempts made: a schedule longer than max_duration_s (or one failing verification) is
    /// discarded and the legs re-planned from a new seed stream while time remains.
    int attempts = 0;
    long tree_states = 0;           ///< states in the planners' trees, all legs
    double duration = 0.0;          ///< schedule length [s]
    double planning_time = 0.0;     ///< wall time in OMPL, all legs [s]
    double solve_time = 0.0;        ///< wall time of the whole call, verification included [s]
    std::vector<double> leg_times;  ///< wall time to each leg's solution [s]

    [[nodiscard]] bool IsSuccess() const { return termination == Termination::kSuccess; }
    [[nodiscard]] std::string BriefReport() const;
    [[nodiscard]] std::string FullReport() const;
  };

  struct Result {
    model::FieldSchedule schedule;  ///< the ramped field, piecewise linear (empty on failure)
    model::VerificationReport verification;
    Summary summary;
  };

  KinodynamicPlanner();  ///< default Options
  explicit KinodynamicPlanner(Options options);

  /// Plans the scenario. Throws model::ScenarioError if the scenario is invalid; planning
  /// outcomes are statuses.
  [[nodiscard]] Result Plan(const model::Scenario& scenario) const;

  [[nodiscard]] const Options& options() const { return options_; }

 private:
  Options options_;
};

/// "rrt", "kpiece1", "sst", "est", "pdst".
const char* AlgorithmName(KinodynamicPlanner::Options::Algorithm algorithm);
/// Parses AlgorithmName's names (case-insensitive); false when unknown.
bool ParseAlgorithm(const std::string& name, KinodynamicPlanner::Options::Algorithm* algorithm);
/// "success", "verification_failed", "time_limit", "duration_exceeded", "invalid_start",
/// "unreachable_waypoint".
const char* TerminationName(KinodynamicPlanner::Summary::Termination termination);

}  // namespace galvaplan::planners
