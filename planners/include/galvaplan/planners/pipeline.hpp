// The planning pipeline: one call from a scenario to a verified field schedule
// (docs/architecture.md, layout).
//
//   collocation       CollocationSolver from its default guess (straight legs at cruise speed)
//   ompl              KinodynamicPlanner (OMPL) alone: feasible, not optimal
//   ompl+collocation  KinodynamicPlanner, then CollocationSolver warm-started from its schedule,
//                     and CollocationSolver from its default guess; the best verified of the
//                     three schedules is returned (so never worse than collocation alone, and
//                     never worse than the planner's feasible schedule), the summary says which
//
// Long routes are planned in overlapping windows (receding-window planning): each solve sees
// the next horizon_waypoints waypoints from the current state — position, heading and the field
// applied there, so the rate limit holds across every join — and the first commit_waypoints
// legs of its solution are kept; the next window starts where they end. Only the obstacles near
// a window enter its problem (ObstacleIndex). Cost and memory then grow linearly with the
// route; a route within one window is solved whole, as before.
//
// Every schedule returned has passed model::VerifySchedule on the full model (the whole route,
// every obstacle); the status is a success only then. The command line (`galvaplan plan`) and a
// user's program call the same function. docs/planning.md compares the methods.
#pragma once

#include <optional>
#include <string>

#include "galvaplan/model/field_schedule.hpp"
#include "galvaplan/model/scenario.hpp"
#include "galvaplan/model/verification.hpp"
#include "galvaplan/optimal_control/collocation.hpp"
#include "galvaplan/planners/kinodynamic_planner.hpp"

namespace galvaplan::planners {

enum class Method { kCollocation, kOmpl, kOmplCollocation };

/// "collocation", "ompl", "ompl+collocation".
const char* MethodName(Method method);
/// Parses MethodName's names; false when unknown.
bool ParseMethod(const std::string& name, Method* method);

struct PlanOptions {
  /// The default: collocation, the best on the benchmarks (docs/performance.md): it solves
  /// every example alone, fastest, and ompl+collocation ends at the same optima.
  Method method = Method::kCollocation;
  /// Waypoints each window plans for (≥ 2), or 0: every route in one problem. Default 3: on
  /// seeded random walks the 3-waypoint windows verify every route and give the shortest
  /// schedules of the sizes tried (docs/planning.md).
  int horizon_waypoints = 3;
  /// Legs of each window's solution that are kept (1 … horizon_waypoints − 1); 0 (the
  /// default): horizon − 2, at least 1. The rest of the window is solved again by the next one,
  /// which therefore knows what follows the kept legs.
  int commit_waypoints = 0;
  /// Routes of up to this many waypoints are solved whole whatever the horizon (default 5:
  /// every example is solved whole). Longer ones in windows.
  int whole_route_waypoints = 5;
  /// A route solved in one problem (horizon 0, or a route within one window) may have at most
  /// this many waypoints: beyond, the problem's size (and Ipopt's memory) grows without bound.
  /// Longer routes fail with a status that says to plan in windows.
  int max_whole_route_waypoints = 200;
  KinodynamicPlanner::Options kinodynamic;
  optimal_control::CollocationSolver::Options collocation;

  /// Empty when valid; else a message naming the option.
  [[nodiscard]] std::string ValidationError() const;
  /// Throws std::invalid_argument with ValidationError() when invalid.
  void Validate() const;
};

struct PlanSummary {
  enum class Termination {
    kSuccess,  ///< a schedule was found and passed verification
    kFailure,  ///< no verified schedule: see message and the stage summaries
  };
  Termination termination = Termination::kFailure;
  Method method = Method::kCollocation;
  std::string message;
  double objective = 0.0;  ///< of the returned schedule (s for min_time, (V/cm)²·s for min_energy)
  double duration = 0.0;   ///< schedule length [s]
  int iterations = 0;      ///< Ipopt iterations (collocation stages) + OMPL tree states
  double solve_time = 0.0;  ///< wall time of the whole call [s]
  /// ompl+collocation returned the planner's schedule (both collocation solves failed or were
  /// worse).
  bool kept_planner_schedule = false;
  /// ompl+collocation: which schedule was returned ("the warm-started collocation", ...).
  std::string chosen;
  /// Windows solved (1 when the route was solved whole).
  int windows = 0;
  std::optional<KinodynamicPlanner::Summary> kinodynamic;
  std::optional<optimal_control::CollocationSolver::Summary> collocation;

  [[nodiscard]] bool IsSuccess() const { return termination == Termination::kSuccess; }
  [[nodiscard]] std::string BriefReport() const;
  [[nodiscard]] std::string FullReport() const;
};

struct PlanResult {
  model::FieldSchedule schedule;  ///< empty on failure
  model::VerificationReport verification;
  PlanSummary summary;
};

/// The objective of a schedule for the scenario: its length (min_time), or ∫|E|² dt in
/// (V/cm)²·s, exact for the piecewise-linear field (min_energy).
double ScheduleObjective(const model::Scenario& scenario, const model::FieldSchedule& schedule);

/// Runs options.method on the scenario. Throws model::ScenarioError for an invalid scenario and
/// std::invalid_argument for invalid options; planning outcomes are statuses.
PlanResult Plan(const model::Scenario& scenario, const PlanOptions& options = {});

}  // namespace galvaplan::planners
