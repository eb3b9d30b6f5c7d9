// galvaplan verify SCENARIO --schedule FILE: full-model forward simulation, per-waypoint
// results and bound checks. Exit 0 only if every waypoint is reached in order and every bound
// holds; 1 otherwise; 2 on bad input.
#include <cmath>
#include <iostream>
#include <memory>

#include "cli_common.hpp"
#include "commands.hpp"
#include "galvaplan/model/scenario_reader.hpp"
#include "galvaplan/model/verification.hpp"
#include "inputs.hpp"
#include "outputs.hpp"
#include "staged_directory.hpp"
#include "validators.hpp"

namespace galvaplan::cli {
namespace {

using namespace galvaplan::model;

struct VerifyFlags {
  std::string scenario;
  std::string schedule;
  int monte_carlo = 0;
  std::uint64_t seed = 1;
  std::string report_dir;
  bool json = false;
};

int RunVerify(const VerifyFlags& o) {
  if (o.monte_carlo < 0 || o.monte_carlo > 100000) {
    throw UsageError("--monte-carlo must be in [0, 100000] cells");
  }
  const Scenario scenario = LoadScenario(o.scenario);
  const FieldSchedule schedule = LoadSchedule(o.schedule);
  if (!o.report_dir.empty()) CheckOutputDirectory(o.report_dir);  // before the work
  VerificationOptions options;
  options.monte_carlo_cells = o.monte_carlo;
  options.seed = o.seed;
  const VerificationReport report = VerifySchedule(scenario, schedule, options);
  const PlanInfo info{"given", report.passed ? "verified" : "verification_failed", 0.0, 0};
  if (o.json) {
    std::cout << SummaryJson(scenario, schedule, report, info).dump(2) << "\n";
  } else {
    std::cout << report.FullReport();
  }
  if (!o.report_dir.empty()) {
    WritePlanOutputs(o.report_dir, scenario, schedule, report, info);
    if (!o.json) std::cout << "report written to " << o.report_dir << "/\n";
  }
  return report.passed ? kExitSuccess : kExitJobFailed;
}

}  // namespace

Command AddVerifyCommand(CLI::App& parent) {
  auto o = std::make_shared<VerifyFlags>();
  CLI::App* app = parent.add_subcommand(
      "verify",
      "Simulate a schedule with the full model from the scenario's start; report each waypoint "
      "(reached in order, when, miss distance) and every bound violation (field magnitude and "
      "rate, chamber, obstacles, duration). Exit 0 only when everything holds.");
  app->add_option("scenario", o->scenario, "scenario file (YAML)")->required();
  app->add_option("--schedule", o->schedule, "field schedule (CSV)")->required();
  app->add_option("--monte-carlo", o->monte_carlo,
                  "also simulate N noisy cells (Sec. 3.5) and report the fraction that reach "
                  "every waypoint");
  app->add_option("--seed", o->seed, "seed of the Monte-Carlo run")
      ->check(SeedValidator())
      ->capture_default_str();
  app->add_option("--report", o->report_dir,
                  "also write schedule.csv, trajectory.csv, summary.json and plot.png here");
  app->add_flag("--json", o->json, "print the summary as JSON");
  return {app, [o] { return RunVerify(*o); }};
}

}  // namespace galvaplan::cli
