// galvaplan plan SCENARIO --out DIR [--method collocation|ompl|ompl+collocation] [--seed N]:
// plans a field schedule, verifies it on the full model and writes DIR/schedule.csv,
// trajectory.csv, summary.json and plot.png — all of them on success, none on failure.
#include <iostream>
#include <memory>

#include "cli_common.hpp"
#include "commands.hpp"
#include "galvaplan/model/scenario_reader.hpp"
#include "galvaplan/optimal_control/collocation.hpp"
#include "inputs.hpp"
#include "outputs.hpp"

namespace galvaplan::cli {
namespace {

struct PlanFlags {
  std::string scenario;
  std::string out;
  std::string method = "collocation";
  std::string scheme = "hermite-simpson";
  int intervals = 0;
  std::uint64_t seed = 1;
  bool verbose = false;
};

int RunPlan(const PlanFlags& o) {
  if (o.method != "collocation" && o.method != "ompl" && o.method != "ompl+collocation") {
    throw UsageError("--method must be collocation, ompl or ompl+collocation, got '" + o.method +
                     "'");
  }
  if (o.scheme != "hermite-simpson" && o.scheme != "trapezoidal") {
    throw UsageError("--scheme must be hermite-simpson or trapezoidal, got '" + o.scheme + "'");
  }
  if (o.intervals != 0 && (o.intervals < 2 || o.intervals > 5000)) {
    throw UsageError("--intervals-per-leg must be in [2, 5000]");
  }
  const model::Scenario scenario = LoadScenario(o.scenario);
  if (o.method != "collocation") {
    std::cerr << "galvaplan plan: no planner available: method '" << o.method
              << "' is not implemented in this version (use --method collocation); nothing was "
                 "written to "
              << o.out << "\n";
    return kExitJobFailed;
  }
  optimal_control::CollocationSolver::Options options;
  options.scheme = o.scheme == "trapezoidal"
                       ? optimal_control::CollocationSolver::Options::Scheme::kTrapezoidal
                       : optimal_control::CollocationSolver::Options::Scheme::kHermiteSimpson;
  if (o.intervals > 0) options.intervals_per_leg = o.intervals;
  options.verbose = o.verbose;
  const auto result = optimal_control::CollocationSolver(options).Solve(scenario);
  std::cout << result.summary.BriefReport() << "\n" << result.verification.FullReport();
  if (!result.summary.IsSuccess()) {
    std::cerr << "galvaplan plan: failed: " << result.summary.message << "; nothing was written to "
              << o.out << "\n";
    return kExitJobFailed;
  }
  const PlanInfo info{o.method, "success", result.summary.solve_time, result.summary.iterations};
  WritePlanOutputs(o.out, scenario, result.schedule, result.verification, info);
  std::cout << "schedule: " << o.out << "/schedule.csv\nplot:     " << o.out << "/plot.png\n";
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
  app->add_option("--method", o->method, "collocation (ompl, ompl+collocation: not yet)")
      ->capture_default_str();
  app->add_option("--scheme", o->scheme, "collocation scheme: hermite-simpson or trapezoidal")
      ->capture_default_str();
  app->add_option("--intervals-per-leg", o->intervals, "mesh intervals per leg (default 20)");
  app->add_option("--seed", o->seed, "seed of the sampling-based planner")->capture_default_str();
  app->add_flag("--verbose", o->verbose, "print Ipopt's iteration log");
  return {app, [o] { return RunPlan(*o); }};
}

}  // namespace galvaplan::cli
