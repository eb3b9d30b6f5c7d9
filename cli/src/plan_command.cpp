// galvaplan plan SCENARIO --out DIR [--method collocation|ompl|ompl+collocation] [--seed N]:
// plans a field schedule, verifies it on the full model and writes DIR/schedule.csv,
// trajectory.csv, summary.json and plot.png — all of them on success, none on failure.
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "cli_common.hpp"
#include "commands.hpp"
#include "galvaplan/model/scenario_reader.hpp"
#include "galvaplan/optimal_control/collocation.hpp"
#include "galvaplan/planners/pipeline.hpp"
#include "inputs.hpp"
#include "outputs.hpp"
#include "staged_directory.hpp"
#include "validators.hpp"

namespace galvaplan::cli {
namespace {

struct PlanFlags {
  std::string scenario;
  std::string out;
  std::string method = planners::MethodName(planners::PlanOptions{}.method);
  std::string scheme = "hermite-simpson";
  std::string guess = "steered";
  std::string planner = "rrt";
  int intervals = -1;  // not given: the solver's default (20)
  int horizon = planners::PlanOptions{}.horizon_waypoints;
  double time_limit = 10.0;
  std::uint64_t seed = 1;
  std::vector<std::string> ipopt_options;
  bool verbose = false;
  bool no_plot = false;
};

int RunPlan(const PlanFlags& o) {
  planners::PlanOptions options;
  if (!planners::ParseMethod(o.method, &options.method)) {
    throw UsageError("--method must be collocation, ompl or ompl+collocation, got '" + o.method +
                     "'");
  }
  if (o.scheme != "hermite-simpson" && o.scheme != "trapezoidal") {
    throw UsageError("--scheme must be hermite-simpson or trapezoidal, got '" + o.scheme + "'");
  }
  if (o.guess != "straight" && o.guess != "steered") {
    throw UsageError("--guess must be straight or steered, got '" + o.guess + "'");
  }
  if (!planners::ParseAlgorithm(o.planner, &options.kinodynamic.algorithm)) {
    throw UsageError("--planner must be rrt, kpiece1, sst, est or pdst, got '" + o.planner + "'");
  }
  if (o.intervals != -1 && (o.intervals < 2 || o.intervals > 5000)) {
    throw UsageError("--intervals-per-leg must be in [2, 5000], got " +
                     std::to_string(o.intervals));
  }
  if (o.horizon < 0 || o.horizon == 1 || o.horizon > 10000) {
    throw UsageError("--horizon-waypoints must be 0 (the whole route) or in [2, 10000], got " +
                     std::to_string(o.horizon));
  }
  if (!(o.time_limit > 0.0 && o.time_limit <= 3600.0)) {
    throw UsageError("--time-limit must be in (0, 3600] s");
  }
  const model::Scenario scenario = LoadScenario(o.scenario);
  CheckOutputDirectory(o.out);  // before the work, not after it
  options.collocation.scheme =
      o.scheme == "trapezoidal"
          ? optimal_control::CollocationSolver::Options::Scheme::kTrapezoidal
          : optimal_control::CollocationSolver::Options::Scheme::kHermiteSimpson;
  options.collocation.initial_guess =
      o.guess == "steered"
          ? optimal_control::CollocationSolver::Options::InitialGuess::kSteered
          : optimal_control::CollocationSolver::Options::InitialGuess::kStraightLegs;
  if (o.intervals > 0) options.collocation.intervals_per_leg = o.intervals;
  for (const std::string& option : o.ipopt_options) {
    const std::size_t eq = option.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == option.size()) {
      throw UsageError("--ipopt-option must be NAME=VALUE, got '" + option + "'");
    }
    options.collocation.ipopt_options.emplace_back(option.substr(0, eq), option.substr(eq + 1));
  }
  options.collocation.verbose = o.verbose;
  options.horizon_waypoints = o.horizon;
  options.kinodynamic.seed = o.seed;
  options.kinodynamic.time_limit = o.time_limit;
  options.kinodynamic.verbose = o.verbose;
  const planners::PlanResult result = planners::Plan(scenario, options);
  if (!result.summary.IsSuccess()) {
    std::cout << result.summary.FullReport();
    // The figures of a failed plan are those of the last schedule tried, which is not written.
    if (!result.verification.waypoints.empty()) {
      std::cout << "the last schedule tried (not written), on the full model:\n"
                << result.verification.FullReport();
    }
    std::cerr << "galvaplan plan: failed: " << result.summary.message << "; nothing was written to "
              << o.out << "\n";
    // Collocation's guesses know the obstacles only as geometry; where no guess leads round them
    // (e.g. a disc across the start's tightest turn toward the waypoint) the sampling planner,
    // which searches the dynamics, may find one. Not when the obstacles provably wall a
    // waypoint off ("cannot be reached"): no method can.
    if (o.method == "collocation" && !scenario.obstacles.empty() &&
        result.summary.message.find("cannot be reached") == std::string::npos) {
      std::cerr << "hint: --method ompl+collocation searches the dynamics for a way round the "
                   "obstacles first and then optimizes it\n";
    }
    return kExitJobFailed;
  }
  if (o.verbose) std::cout << result.summary.FullReport();
  std::cout << result.verification.FullReport();
  const PlanInfo info{o.method, "success", result.summary.solve_time, result.summary.iterations};
  WritePlanOutputs(o.out, scenario, result.schedule, result.verification, info, !o.no_plot);
  std::cout << result.summary.BriefReport() << "\nschedule: " << o.out << "/schedule.csv\n";
  if (!o.no_plot) std::cout << "plot:     " << o.out << "/plot.png\n";
  return kExitSuccess;
}

}  // namespace

Command AddPlanCommand(CLI::App& parent) {
  auto o = std::make_shared<PlanFlags>();
  CLI::App* app = parent.add_subcommand(
      "plan",
      "Plan a field schedule through the scenario's waypoints and verify it on the full model; "
      "writes DIR/schedule.csv, trajectory.csv, summary.json and plot.png (none on failure).");
  app->add_option("scenario", o->scenario, "scenario file (YAML)")->required();
  app->add_option("--out", o->out, "output directory")->required();
  app->add_option("--method", o->method, "collocation, ompl or ompl+collocation")
      ->capture_default_str();
  app->add_option("--planner", o->planner, "OMPL planner: rrt, kpiece1, sst, est or pdst")
      ->capture_default_str();
  app->add_option("--time-limit", o->time_limit, "OMPL planning budget, all legs [s]")
      ->capture_default_str();
  app->add_option("--scheme", o->scheme, "collocation scheme: hermite-simpson or trapezoidal")
      ->capture_default_str();
  app->add_option("--guess", o->guess,
                  "collocation's initial guess: steered (a simulated steering law; straight legs "
                  "where it meets a wall or an obstacle) or straight (legs)")
      ->capture_default_str();
  app->add_option("--intervals-per-leg", o->intervals, "mesh intervals per leg (default 20)");
  app->add_option("--horizon-waypoints", o->horizon,
                  "plan routes of more than 5 waypoints in overlapping windows of this many "
                  "waypoints, from the state the last kept leg ends in (0: the whole route in one "
                  "problem)")
      ->capture_default_str();
  app->add_option("--seed", o->seed, "seed of the sampling-based planner")
      ->check(SeedValidator())
      ->capture_default_str();
  app->add_option("--ipopt-option", o->ipopt_options,
                  "an Ipopt option for the collocation solver, NAME=VALUE (repeatable)");
  app->add_flag("--verbose", o->verbose, "print Ipopt's iteration log and OMPL's messages");
  app->add_flag("--no-plot", o->no_plot,
                "do not draw plot.png (the plot is most of the wall time)");
  return {app, [o] { return RunPlan(*o); }};
}

}  // namespace galvaplan::cli
