// Optimal field schedules by direct collocation (Ipopt), verified by full-model simulation.
//
// Transcription (docs/optimal_control.md). The overdamped model ẋ = f(x, E), x = (X, Y, φ), on a
// mesh of N intervals per leg; leg k ends at waypoint k and has its own free duration T_k, so
// h_k = T_k / N. Variables: the state and the field (Ex, Ey) at every node (legs share their
// boundary node: continuity), and the T_k. The field is piecewise linear between nodes — exactly
// the schedule that is written — so its rate |ΔE| / h is constant within an interval.
//   trapezoidal:     x_{i+1} − x_i − (h/2)(f_i + f_{i+1}) = 0
//   Hermite–Simpson: x_m = (x_i + x_{i+1})/2 + (h/8)(f_i − f_{i+1}),  E_m = (E_i + E_{i+1})/2,
//                    x_{i+1} − x_i − (h/6)(f_i + 4 f(x_m, E_m) + f_{i+1}) = 0
// With the scenario's planned_sway (a cell whose sway phase is known, Sec. 3.5), the cilia act at
// the swayed axis: f is evaluated at φ + φ̄(t), φ̄(t) = atan(−a sin(ν t + θ)) (sway.hpp), and φ is
// the sway's mean axis. The node times t_j become variables (t_0 = 0, t_{i+1} − t_i − h_i = 0,
// linear rows), so each defect depends on its two node times as well (the Hermite–Simpson
// midpoint at (t_i + t_{i+1})/2), and its Jacobian and Hessian stay local; verification and
// mesh refinement run on the same swaying model.
// With the scenario's planned_response_lag τ (a rig whose cell acts on E_c, Ė_c = (E_a − E_c)/τ,
// as the plant's), the node's field is the acting one, E_c, and the applied field A_j — the
// schedule that is written, linear between nodes — is two more variables per node, tied to it by
// the exact first-order hold over each interval: with s = h/τ, φ = e^(−s), q = (1 − φ)/s,
//   E_c,{i+1} − φ E_c,i − (q − φ) A_i − (1 − q) A_{i+1} = 0
// (linear in the fields, smooth in h). The field's bounds, rate and objective terms then hold on
// A; the turn-rate rows and the dynamics on E_c; E_c,0 is fixed to the start's acting field.
// Constraints: x_0 = start; E_min² ≤ |E_j|² ≤ E_max² at every node and E_i·E_{i+1} ≥ E_min²
// on every interval (with the nodes' bounds this keeps |E| ≥ E_min along the whole linear
// interval: Bernstein form); |E_{i+1} − E_i|² ≤ (rate · h)² on every interval; the last node of leg
// k within (1 − waypoint_margin) of waypoint k's radius, and cos(φ − φ_k) ≥ cos((1 −
// waypoint_margin) tol_k) when a heading is given; every obstacle cleared by its radius +
// obstacle_margin at every node, and at every interval's chord midpoint by that plus the sagitta
// bound κ|p_{i+1} − p_i|², κ = 1/(8 R_min) (the path's curvature is at most 1/R_min, R_min the
// tightest turn, so it leaves the chord by at most about that); the chamber, shrunk by
// chamber_margin, as bounds on X and Y; Σ T_k ≤ max_duration_s when given. Objectives: min_time Σ
// T_k; min_energy ∫|E|² dt (trapezoidal; bounded with or without max_duration_s: |E| ≥ E_min makes
// it at least E_min² T, and the cell cannot swim slower than v0); both plus rate_penalty · Σ_i
// |E_{i+1} − E_i|² (V/cm)² so schedules do not chatter where the objective is flat. Scaling: mm,
// rad, V/cm, s — every variable and constraint is O(1). Derivatives: exact. Constraint Jacobian and
// Hessian of the Lagrangian from the model's closed form (OverdampedDynamics::RatesT) by
// forward-mode automatic differentiation (nested for second order), with the sparsity computed
// once. The kink of F at |L cos θ| = l is smoothed over a band of kink_smoothing · l² in L²cos²φ (a
// C² blend of Eq. 6's two branches); the verification on the exact full model bounds it. Initial
// guess: straight legs at cruise speed with the field along each leg (at 0.8 E_max, off the
// bound); a leg to a waypoint more than 135° off the heading (the first leg: 60°, from the fixed
// start heading, when the waypoint is outside the turn's circle) starts on the tightest turn; a
// first waypoint inside that circle is reached by turning away, then toward it; a leg that
// crosses an obstacle bends round it by one corner, or, when that is blocked too, follows a grid
// shortest path pulled taut; or any schedule (warm start). By default the guess is the simulated
// schedule of a steering law that swims the optima's off-axis arcs (steered_guess.hpp), and the
// straight legs only where that law gives way (walls, obstacles, loops, misses, a failed solve).
// When the first solve from the default guess fails, legs to a waypoint inside the tightest turning
// circle on its side are rebuilt round the other side and the solve is repeated once. Mesh
// refinement: after each solve the schedule is verified on the full model; if it fails, every
// interval whose local error (the node against an accurate integration from the previous node)
// exceeds a tolerance from the margins is halved, and the solver restarts from the interpolated
// solution (with a small fixed barrier), up to max_refinements. Ipopt runs a monotone barrier (μ₀ =
// 1e-2; 1e-4 from a warm start) and solves its KKT systems by a sparse LDLᵀ with a MUMPS
// fallback (linear_solver).
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "galvaplan/model/field_schedule.hpp"
#include "galvaplan/model/scenario.hpp"
#include "galvaplan/model/verification.hpp"

namespace galvaplan::optimal_control {

class CollocationSolver {
 public:
  struct Options {
    enum class Scheme { kTrapezoidal, kHermiteSimpson };
    enum class Hessian { kExact, kLimitedMemory };
    enum class LinearSolver { kSparseLdlt, kMumps };
    enum class InitialGuess { kStraightLegs, kSteered };

    /// Collocation scheme. Hermite–Simpson is fourth order in h (trapezoidal: second).
    Scheme scheme = Scheme::kHermiteSimpson;
    /// Intervals per leg on the first solve (≥ 2).
    int intervals_per_leg = 20;
    /// Times the mesh is refined when verification fails (≥ 0): the intervals whose local error
    /// (against an accurate integration) exceeds a tolerance derived from the margins are
    /// halved; all of them when none does.
    int max_refinements = 2;
    /// Guess when no warm start is given. kSteered (default): the schedule of a steering law
    /// that swims the optima's arcs (field 70° off the heading, a searched switch of side per
    /// leg, round obstacles by the straight legs' corners, each passed on its disc or through a
    /// gate on its outer side, looking one corner ahead), simulated, so the guess obeys the
    /// dynamics; it ignores heading windows, and when its path meets a wall or an obstacle,
    /// loops, or misses a waypoint, or the first solve from it fails, the straight legs are
    /// used (the message says so). kStraightLegs: straight legs at cruise speed with the field
    /// along each leg at 0.8 E_max (round obstacles, turning first to a waypoint behind).
    /// Which takes fewer iterations where: docs/optimal_control.md.
    InitialGuess initial_guess = InitialGuess::kSteered;
    /// Ipopt's Hessian: exact (AD) or its limited-memory quasi-Newton approximation.
    Hessian hessian = Hessian::kExact;
    /// Solver of Ipopt's KKT systems. kSparseLdlt: SuiteSparse's sparse LDLᵀ in an AMD order
    /// (1×1 pivots, a 1e-9 static regularization, every pivot checked against a relative
    /// tolerance), with MUMPS factorizing the matrices whose pivots fail that check and those
    /// Ipopt asks to be factorized more accurately; handed to Ipopt in MA27's calling
    /// convention (docs/optimal_control.md). Its small fixed cost per call suits these small,
    /// banded systems. kMumps: Debian's Ipopt's MUMPS for every factorization.
    LinearSolver linear_solver = LinearSolver::kSparseLdlt;
    /// Ipopt's convergence tolerance (on the scaled problem).
    double tolerance = 1e-7;
    /// Ipopt's iteration limit per solve.
    int max_iterations = 300;
    /// Band of the kink smoothing in units of l² (0 = the exact, kinked model).
    double kink_smoothing = 0.01;
    /// Waypoint discs (and heading windows) are shrunk by this fraction for the solver, so that
    /// the full model, which lags the overdamped one by ≲ 0.5 µm, still reaches them.
    double waypoint_margin = 0.2;
    /// Clearance added to every obstacle's radius [m].
    double obstacle_margin = 5e-6;
    /// Distance kept from the chamber walls [m].
    double chamber_margin = 5e-6;
    /// Weight of Σ_i |E_{i+1} − E_i|² (field in V/cm) added to the objective, in the objective's
    /// units per (V/cm)²: a 1 V/cm step between nodes costs 0.1 ms of min_time.
    double rate_penalty = 1e-4;
    /// Further Ipopt options, name and value as in an ipopt.opt file (e.g. {"mu_init", "1e-2"}),
    /// applied after galvaplan's own settings. Empty by default. Solve() throws
    /// std::invalid_argument naming the option when Ipopt rejects a name or a value.
    std::vector<std::pair<std::string, std::string>> ipopt_options;
    /// Print Ipopt's iteration log (off by default).
    bool verbose = false;
    /// Check Ipopt's derivative checker (second order) before solving; the result goes in the
    /// summary. For tests and debugging: it costs many evaluations.
    bool check_derivatives = false;

    /// Empty when valid; else a message naming the option.
    [[nodiscard]] std::string ValidationError() const;
    /// Throws std::invalid_argument with ValidationError() when invalid.
    void Validate() const;
  };

  struct Summary {
    enum class Termination {
      kSuccess,             ///< converged and the schedule passed verification
      kVerificationFailed,  ///< converged, but the full model misses a waypoint or a bound
      kInfeasible,          ///< Ipopt found the constraints locally infeasible, or Ipopt
                            ///< failed and the obstacles provably wall a waypoint off
      kIterationLimit,      ///< Ipopt stopped at max_iterations
      kSolverFailure,       ///< any other Ipopt failure (restoration, evaluation errors, …)
      kInvalidProblem,      ///< the scenario or the warm start breaks the rules
    };
    Termination termination = Termination::kSolverFailure;
    std::string message;
    int iterations = 0;      ///< Ipopt iterations, all solves
    int solves = 0;          ///< solves (1 + mesh refinements done)
    int intervals = 0;       ///< mesh intervals of the last solve, all legs
    double objective = 0.0;  ///< final objective (s for min_time, (V/cm)²·s for min_energy)
    double duration = 0.0;   ///< schedule length [s]
    double constraint_violation = 0.0;  ///< Ipopt's final infeasibility (scaled units)
    double solve_time = 0.0;            ///< wall time of the whole solve, verification included [s]
    std::optional<bool> derivative_check_passed;  ///< when check_derivatives was set
    int kkt_factorizations = 0;                   ///< all solves (see Attempt)
    int kkt_fallbacks = 0;  ///< all solves: of kkt_factorizations, made by MUMPS

    /// One Ipopt solve: which guess it started from, on which mesh, and how it ended (Ceres'
    /// "given / used": what was asked for and what happened).
    struct Attempt {
      /// "warm start", "steered", "straight legs", "round the far side" (a fallback of the
      /// straight legs), "refined" (the previous solution on a finer mesh).
      std::string guess;
      int intervals = 0;   ///< mesh intervals, all legs
      int iterations = 0;  ///< Ipopt iterations
      Termination termination =
          Termination::kSolverFailure;  ///< of this solve (before verification)
      double time = 0.0;                ///< wall time of this solve [s]
      /// KKT factorizations of this solve, and how many of them MUMPS made because the sparse
      /// LDLᵀ rejected a pivot or Ipopt asked for more accuracy (linear_solver kSparseLdlt;
      /// both 0 with kMumps).
      int kkt_factorizations = 0;
      int kkt_fallbacks = 0;
    };
    std::vector<Attempt> attempts;  ///< in order; solves == attempts.size()

    [[nodiscard]] bool IsSuccess() const { return termination == Termination::kSuccess; }
    [[nodiscard]] std::string BriefReport() const;
    [[nodiscard]] std::string FullReport() const;
  };

  struct Result {
    model::FieldSchedule schedule;  ///< piecewise linear, rows at the mesh nodes
    model::VerificationReport verification;
    Summary summary;
  };

  CollocationSolver();  ///< default Options
  explicit CollocationSolver(Options options);

  /// Solves the scenario; `warm_start` (e.g. from the OMPL planner, or the rest of a previous
  /// solution) replaces the default guess: simulated from the start, it seeds the legs whose
  /// waypoints it reaches, straight legs the others.
  /// Throws model::ScenarioError if the scenario is invalid. Solver outcomes are statuses.
  [[nodiscard]] Result Solve(const model::Scenario& scenario,
                             const model::FieldSchedule* warm_start = nullptr) const;

  [[nodiscard]] const Options& options() const { return options_; }

 private:
  Options options_;
};

/// "success", "verification_failed", "infeasible", "iteration_limit", "solver_failure",
/// "invalid_problem".
const char* TerminationName(CollocationSolver::Summary::Termination termination);

}  // namespace galvaplan::optimal_control
