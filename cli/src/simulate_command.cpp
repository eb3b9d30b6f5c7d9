// galvaplan simulate SCENARIO --schedule FILE --out FILE [--model full|overdamped]
//                    [--noise --seed N]: forward simulation from the scenario's start.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>

#include "atomic_file.hpp"
#include "cli_common.hpp"
#include "commands.hpp"
#include "galvaplan/model/integrators.hpp"
#include "galvaplan/model/scenario_reader.hpp"
#include "galvaplan/model/units.hpp"
#include "inputs.hpp"
#include "outputs.hpp"
#include "validators.hpp"

namespace galvaplan::cli {
namespace {

using namespace galvaplan::model;

struct SimulateFlags {
  std::string scenario;
  std::string schedule;
  std::string out;
  std::string model = "full";
  bool noise = false;
  std::uint64_t seed = 1;
  double duration_s = 0.0;
  double rate_hz = 100.0;
};

int RunSimulate(const SimulateFlags& o) {
  if (o.model != "full" && o.model != "overdamped") {
    throw UsageError("--model must be 'full' or 'overdamped', got '" + o.model + "'");
  }
  if (!std::isfinite(o.rate_hz) || o.rate_hz <= 0.0 || o.rate_hz > 1e5) {
    throw UsageError("--output-rate-hz must be in (0, 1e5]");
  }
  if (!std::isfinite(o.duration_s) || o.duration_s < 0.0 || o.duration_s > 1e5) {
    throw UsageError("--duration-s must be in [0, 1e5] (0: the schedule's length)");
  }
  const Scenario scenario = LoadScenario(o.scenario);
  const FieldSchedule schedule = LoadSchedule(o.schedule);
  SimulationOptions so;
  so.duration = o.duration_s > 0.0 ? o.duration_s : schedule.Duration();
  if (!(so.duration > 0.0)) {
    throw UsageError("the schedule '" + o.schedule + "' has length 0; pass --duration-s");
  }
  so.output_interval = 1.0 / o.rate_hz;
  if (so.duration / so.output_interval > 5e6) {
    throw UsageError("--output-rate-hz gives more than 5e6 rows; lower it");
  }
  std::unique_ptr<SwayPath> sway;
  if (o.noise) sway = std::make_unique<SwayPath>(SwayParameters{}, so.duration, o.seed);

  AtomicFile file(o.out);
  if (o.model == "full") {
    const ExponentialIntegrator sim{FullDynamics(scenario.cell)};
    WriteTrajectoryCsv(file.stream(),
                       sim.Simulate(FullDynamics::AtRest(scenario.start.x, scenario.start.y,
                                                         scenario.start.heading),
                                    schedule, so, sway.get()),
                       schedule);
  } else {
    const AdaptiveIntegrator sim{OverdampedDynamics(scenario.cell)};
    WriteTrajectoryCsv(file.stream(),
                       sim.Simulate({scenario.start.x, scenario.start.y, scenario.start.heading},
                                    schedule, so, sway.get()),
                       schedule);
  }
  file.Commit();
  std::cout << "wrote " << o.out << " (" << o.model << " model, " << so.duration << " s)\n";
  return kExitSuccess;
}

}  // namespace

Command AddSimulateCommand(CLI::App& parent) {
  auto o = std::make_shared<SimulateFlags>();
  CLI::App* app = parent.add_subcommand(
      "simulate",
      "Forward simulation of a field schedule from the scenario's start. Writes the trajectory "
      "CSV t_s,X_um,Y_um,phi_deg,Ex_V_per_cm,Ey_V_per_cm.");
  app->add_option("scenario", o->scenario, "scenario file (YAML)")->required();
  app->add_option("--schedule", o->schedule, "field schedule (CSV t_s,Ex_V_per_cm,Ey_V_per_cm)")
      ->required();
  app->add_option("--out", o->out, "trajectory CSV to write")->required();
  app->add_option("--model", o->model, "full (Eq. 10) or overdamped")->capture_default_str();
  app->add_flag("--noise", o->noise, "spiral sway and brown noise of Sec. 3.5");
  app->add_option("--seed", o->seed, "seed of the noise")
      ->check(SeedValidator())
      ->capture_default_str();
  app->add_option("--duration-s", o->duration_s, "simulated time [s] (default: the schedule's)");
  app->add_option("--output-rate-hz", o->rate_hz, "rows per second of the trajectory")
      ->capture_default_str();
  return {app, [o] { return RunSimulate(*o); }};
}

}  // namespace galvaplan::cli
