// Re-planning: a collocation problem built once and solved many times (the acados / Crocoddyl
// pattern), for controllers that re-plan the rest of a route from the state a cell is in.
//
// A ReplanningProblem keeps, per problem structure (the number of waypoints ahead, which of
// them have heading windows, whether the start carries a field and a sway), the transcription —
// its sparsity recorded once, its automatic-differentiation workspaces — and an initialized
// Ipopt application; each Solve only re-parameterises them: the start state (position, heading,
// and the field applied at that moment, fixed at the first node so the schedule joins the one
// it continues within the rate limit), the waypoints still to reach, the time already spent
// against max_duration_s, the sway's phase and, optionally, the cell's parameters (the
// dynamics and the tightest turn of the transcription's sagitta bound). The KKT ordering (the
// approximate-minimum-degree permutation of galvaplan's LDLᵀ) is computed once per structure
// and reused.
//
// Warm start. The previous solution, shifted in time to the new start (its schedule from
// start.time − previous.time on), re-simulated from the new state: it seeds the legs whose
// waypoints it still reaches, straight legs the rest (e.g. a waypoint that came into the
// window). Two such candidates are tried — the last successful solve and the schedule given to
// Seed (the plan a controller starts with, which covers the whole route) — and the one that
// reaches more of the window's waypoints seeds the solve (a shift that passes a disc by within
// Options::warm_start_capture of its edge counts as reaching it, its leg cut at the closest
// approach). With neither, or when neither shift reaches a waypoint, the collocation solver's
// default guess (steered_guess.hpp, then straight legs) — which a small iteration cap may not
// be enough for.
//
// The other side. Every guess goes round an obstacle on one side, and Ipopt keeps it: the
// problem has a local optimum on each side. With Options::try_other_side a first leg that can
// pass its first obstacle either way is solved a second time from straight legs round the side
// the first guess did not take, and the plan of the lower objective is returned
// (Summary::other_side says which). With Options::concurrent_sides the two solves run at once,
// the second in a thread of its own on a twin of the structure (its own transcription and
// Ipopt application, built once like the first): each solve is the same as alone, so the
// result is the sequential one (under an iteration cap, bit for bit), in the wall time of the
// longer solve instead of the sum.
//
// Budget. An iteration cap (deterministic: the same inputs give the same result whatever the
// load — the closed-loop simulation uses it), and optionally a wall-clock deadline and a cancel
// flag, both honoured at Ipopt's next iteration through its intermediate callback (a real rig
// re-plans in a background thread). A solve stopped by its budget is a status; its schedule is
// returned unverified for inspection only.
//
// Every successful solve is verified on the full model from the start state (verification.hpp,
// the start field included). Mesh refinement is not done: a re-plan that fails verification is
// reported as such, and the caller keeps its previous plan.
#pragma once

#include <atomic>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "galvaplan/model/field_schedule.hpp"
#include "galvaplan/model/scenario.hpp"
#include "galvaplan/model/simulation.hpp"
#include "galvaplan/model/verification.hpp"
#include "galvaplan/optimal_control/collocation.hpp"

namespace galvaplan::optimal_control {

/// The state a plan starts from.
struct StartState {
  model::Pose pose;  ///< position [m] and heading [rad]
  /// The field applied at that moment [V/m]; empty: free, as at the start of a run.
  std::optional<model::FieldVector> field;
  /// With the scenario's planned_response_lag: the field the cell acts on at that moment [V/m]
  /// (model::Scenario::start_acting_field). Empty: `field`, the lag settled.
  std::optional<model::FieldVector> acting_field;
  /// The moment on the caller's clock [s]: the returned schedule's t = 0 is this time; it also
  /// counts against the scenario's max_duration_s and shifts the previous solution.
  double time = 0.0;
  /// The cell's spiral sway with its phase θ at this moment (sway.hpp; t = 0 of the plan): the
  /// plan is made, warm-started and verified on the swaying model (model::Scenario::
  /// planned_sway). Empty: on the scenario's own model (its planned_sway, if any, is dropped).
  std::optional<model::SwayParameters> sway;
  /// The cell to plan for, e.g. the scenario's with a controller's estimate of the cell's speed
  /// and torque applied (EstimatedCell in control/). It is a parameter of the problem, not of
  /// its structure: a new cell re-parameterises the transcription. Empty: the scenario's cell.
  std::optional<model::CellParameters> cell;
};

class ReplanningProblem {
 public:
  struct Options {
    /// Scheme, mesh (intervals_per_leg), margins, tolerance, Ipopt options. Its
    /// max_iterations and max_refinements are not used: the Budget caps each solve, and
    /// re-plans are not refined. The tolerance defaults to 1e-5 here (1e-7 for a plan): each
    /// re-plan is verified on the full model anyway, and on mid-route re-plans of random walks
    /// it takes 10 % fewer iterations than 1e-7 and verifies as often (docs/planning.md).
    CollocationSolver::Options collocation = DefaultCollocation();
    static CollocationSolver::Options DefaultCollocation() {
      CollocationSolver::Options o;
      o.tolerance = 1e-5;
      return o;
    }
    /// Verify each converged schedule on the full model (default true).
    bool verify = true;
    /// When the first leg passes an obstacle that can be passed on either side, also solve
    /// from the straight legs round the side the guess does not take (a second solve, with its
    /// own max_iterations and what is left of the wall-clock budget) and return the successful
    /// plan of the lower objective. A solve keeps the side of its guess (a warm start the previous
    /// plan's, the default guess the side the straight line passes), and which side is better
    /// depends on where the cell is, where it heads and how it sways: a cell whose sway turns it
    /// right when the plan goes left fights the sway at its fastest. Default false (the
    /// receding-horizon controller turns it on: control/receding_horizon.hpp).
    bool try_other_side = false;
    /// With try_other_side, run the second solve concurrently with the first, in a thread
    /// started for it, on the structure's twin (see above). Both get the whole wall-clock
    /// budget, and the second is kept even when the first stops at the deadline. Default false
    /// (the receding-horizon controller turns it on: on a rig the two solves round the obstacle
    /// example's disc take the median re-plan from ~45 ms to the longer solve's;
    /// docs/performance.md).
    bool concurrent_sides = false;
    /// How far past a waypoint's disc the previous solution, shifted and re-simulated from the
    /// new start, may pass and still seed the solve [m]: its leg then ends at its closest
    /// approach, and the solve closes the gap. Default 0: the shift must reach the disc. A
    /// swaying plan re-simulated from where the cell really is seldom reaches a small disc (on
    /// turn90 under the reference condition three re-plans in four then start from the default
    /// guess); 100 µm halves the median solve time and cuts the failed solves on turn90 and the
    /// obstacle by a fifth, for 0–3 % on the median completion (docs/control.md, "Warm
    /// starts").
    double warm_start_capture = 0.0;

    /// Empty when valid; else a message naming the option.
    [[nodiscard]] std::string ValidationError() const;
  };

  struct Budget {
    int max_iterations = 100;  ///< Ipopt iterations, ≥ 1
    /// Wall-clock limit of the solve [s] from the call; empty: none.
    std::optional<double> wall_time;
    /// Set (from any thread) to stop the solve at Ipopt's next iteration; may be null.
    const std::atomic<bool>* cancel = nullptr;
  };

  struct Summary {
    enum class Termination {
      kSuccess,             ///< converged and verified (or converged, when verify is off)
      kVerificationFailed,  ///< converged, but the full model misses a waypoint or a bound
      kIterationLimit,      ///< Budget::max_iterations reached
      kDeadline,            ///< Budget::wall_time passed
      kCancelled,           ///< Budget::cancel was set
      kInfeasible,          ///< Ipopt found the constraints locally infeasible
      kSolverFailure,       ///< any other Ipopt failure
      kInvalidProblem,      ///< the start or the waypoints break the scenario's rules
    };
    Termination termination = Termination::kSolverFailure;
    std::string message;
    int iterations = 0;      ///< Ipopt iterations, both solves with try_other_side
    double objective = 0.0;  ///< the returned iterate's (s for min_time, (V/cm)²·s for min_energy)
    double solve_time = 0.0;             ///< wall time of the call [s]
    bool warm_started = false;           ///< seeded by the previous solution
    bool built = false;                  ///< this structure's transcription was built by this call
    bool other_side_tried = false;       ///< try_other_side made a second solve
    bool other_side_concurrent = false;  ///< that second solve ran at once with the first
    bool other_side = false;             ///< the plan returned is that second solve's
    int legs = 0;                        ///< waypoints planned for

    [[nodiscard]] bool IsSuccess() const { return termination == Termination::kSuccess; }
    [[nodiscard]] std::string BriefReport() const;
    [[nodiscard]] std::string FullReport() const;
  };

  struct Result {
    /// From t = 0 (= start.time); its first row is the start field when one was given. Empty
    /// when the solve produced no iterate.
    model::FieldSchedule schedule;
    model::VerificationReport verification;  ///< when verified
    Summary summary;
  };

  /// The scenario gives the cell, the field bounds, the chamber, the obstacles, the objective
  /// and max_duration_s; its start and waypoints are replaced by each Solve's. Throws
  /// model::ScenarioError when it is invalid and std::invalid_argument on invalid options.
  ReplanningProblem(const model::Scenario& scenario, Options options);
  explicit ReplanningProblem(const model::Scenario& scenario);  ///< default Options
  ~ReplanningProblem();
  ReplanningProblem(const ReplanningProblem&) = delete;
  ReplanningProblem& operator=(const ReplanningProblem&) = delete;

  /// Plans from `start` through `waypoints` (in order, at least one) within `budget`. Throws
  /// std::invalid_argument for an invalid budget; every other outcome is a status.
  [[nodiscard]] Result Solve(const StartState& start, const std::vector<model::Waypoint>& waypoints,
                             const Budget& budget);
  /// Solve with the default Budget (100 iterations, no deadline).
  [[nodiscard]] Result Solve(const StartState& start,
                             const std::vector<model::Waypoint>& waypoints);
  /// Forgets the previous solve and the seed: the next solve starts from the default guess.
  void Reset();
  /// Takes `schedule`, starting at `time` on the caller's clock, as the route's plan — the plan
  /// a controller starts with — a warm start for every later solve (see above); forgets the
  /// previous solve.
  void Seed(double time, const model::FieldSchedule& schedule);

  /// Problem structures built so far (each kept for later solves).
  [[nodiscard]] int structures() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// "success", "verification_failed", "iteration_limit", "deadline", "cancelled", "infeasible",
/// "solver_failure", "invalid_problem".
const char* TerminationName(ReplanningProblem::Summary::Termination termination);

}  // namespace galvaplan::optimal_control
