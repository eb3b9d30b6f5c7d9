// galvaplan plan SCENARIO --out DIR [--method collocation|ompl|ompl+collocation] [--seed N].
// No planning method is implemented yet: after checking its input, plan exits with status 1
// ("no planner available") and writes nothing. The outputs it will write are those of
// outputs.hpp (exercised today by `verify --report`).
#include <iostream>
#include <memory>

#include "cli_common.hpp"
#include "commands.hpp"
#include "galvaplan/model/scenario_reader.hpp"

namespace galvaplan::cli {
namespace {

struct PlanFlags {
  std::string scenario;
  std::string out;
  std::string method = "ompl+collocation";
  std::uint64_t seed = 1;
};

int RunPlan(const PlanFlags& o) {
  if (o.method != "collocation" && o.method != "ompl" && o.method != "ompl+collocation") {
    throw UsageError("--method must be collocation, ompl or ompl+collocation, got '" + o.method +
                     "'");
  }
  try {
    model::ReadScenarioFile(o.scenario);
  } catch (const model::ScenarioError& e) {
    throw UsageError(e.what());
  }
  std::cerr << "galvaplan plan: no planner available: method '" << o.method
            << "' is not implemented in this version; nothing was written to " << o.out << "\n";
  return kExitJobFailed;
}

}  // namespace

Command AddPlanCommand(CLI::App& parent) {
  auto o = std::make_shared<PlanFlags>();
  CLI::App* app = parent.add_subcommand(
      "plan",
      "Plan a field schedule through the scenario's waypoints and verify it; writes "
      "DIR/schedule.csv, trajectory.csv, summary.json and plot.png.");
  app->add_option("scenario", o->scenario, "scenario file (YAML)")->required();
  app->add_option("--out", o->out, "output directory")->required();
  app->add_option("--method", o->method, "collocation, ompl or ompl+collocation")
      ->capture_default_str();
  app->add_option("--seed", o->seed, "seed of the sampling-based planner")->capture_default_str();
  return {app, [o] { return RunPlan(*o); }};
}

}  // namespace galvaplan::cli
