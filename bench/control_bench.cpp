// Closed loop: what each controller achieves in the plant's world, and how fast the plant runs.
//
// BM_Reference/<example>/<controller>: 200 cells of the reference condition (the scenario's
// plant: block defaults): counters success (fraction), ci_low, ci_high (Wilson 95 %),
// median_s (completion, successful cells), nominal_s (the collocation plan's duration),
// clipped (electrode ticks clipped per cell).
// The tracking controller (tracking) and the receding-horizon one (receding-horizon, which
// re-plans every 100 ms) follow the plan made on TrackingScenario with the controller's default
// reserve (control::DefaultReserve: a turn reserve of 0.25 for the tracker, 0.1 for the
// re-planner); tracked_s is its duration, ratio = median_s / nominal_s; for the re-planner
// replan_failed_share and replan_cold_share, the shares of its re-plans that failed and that
// started from the default guess.
// BM_NoSway/<example>/tracking: the reference condition with the sway switched off, 200 cells.
// BM_Perturbation/<example>/<perturbation>: open-loop under one perturbation alone (sway,
// mismatch, start error or camera; everything else off), 200 cells: success.
// BM_Envelope/<example>/<perturbation>: the receding-horizon controller (50 cells) under the
// reference condition with one perturbation pushed (camera30, latency50, mismatch20, lag300,
// sway1.5): success, median, and the failures by kind.
// BM_RandomChains/<controller>: the reference condition on 40 seeded random three-waypoint chains
// (random_chains.hpp; receding-horizon-nominal-cell: the re-planner for the nominal cell on the
// tracker's reserve, plan_with_estimated_cell off and a turn reserve of 0.25, its field aimed
// ahead of the axis, its blind field the plan's and its judge on the discs' rims:
// follow_plans_field_side and blind_field_along_route off, judge_margin_sigmas 0), 200 cells each
// (receding-horizon: 10 each), a deadline of 10× the chain's nominal plan, pooled: success,
// ci_low, ci_high (Wilson 95 % over all cells), worst_chain (the lowest chain's success),
// median_ratio (over chains, of each chain's median completion over its nominal plan),
// plan_failed (chains with no nominal plan, or no plan to follow on either controller's reserve:
// left out for every controller), relaxed (chains whose plan to follow — on the controller's
// default reserve, control::DefaultReserve — needed a smaller one, control::RelaxedReserves, as
// galvaplan track does). Each chain's result goes to stderr as it completes.
//
// BM_RecedingHorizonUpdate/<example>: the receding-horizon controller's Update timed tick by
// tick (10 cells, one thread): p50_us, p99_us over all ticks; after_solve_p50_us,
// after_solve_p99_us over the ticks right after a re-plan's solve ran in BackgroundWork on the
// same core (its share: after_solve_share); rest_p99_us over the others. obstacle/sequential-
// sides: with the two solves round the disc one after the other (concurrent_sides off).
//
// BM_RecedingHorizonThreaded/<example>: threaded mode at a rig's pace (one tick per wall-clock
// millisecond, the solver in the worker thread), 5 cells: Update's p50_us, p99_us, p999_us,
// max_us, the share of re-plans installed (installed_share) and stopped at the solver's
// wall-clock deadline (deadline_share), and the solves' wall time (replan_p50_ms, replan_p99_ms);
// /capture100: the same with the re-plans' warm_start_capture at 100 µm; obstacle/sequential-
// sides: with the two solves round the disc one after the other (concurrent_sides off), the
// baseline of the default's concurrent ones.
//
// BM_PlantSpeed vs BM_PlantSpeedBaseline: 200 cells × 10 s of simulated time, 2 threads — the
// closed-loop plant under a constant field (controller, camera, judge, 1 kHz ticks) against
// the schedule integrator's Monte Carlo (model/monte_carlo.hpp) on the same cells at the same
// 1 ms step, in the same run.
//
// Run: build/bench/control_bench [--benchmark_filter=...]
#include <benchmark/benchmark.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "closed_loop_support.hpp"
#include "galvaplan/control/baselines.hpp"
#include "galvaplan/control/closed_loop.hpp"
#include "galvaplan/control/controllers.hpp"
#include "galvaplan/control/receding_horizon.hpp"
#include "galvaplan/control/tracking.hpp"
#include "galvaplan/model/monte_carlo.hpp"
#include "galvaplan/model/plant.hpp"
#include "galvaplan/model/scenario_reader.hpp"
#include "galvaplan/planners/pipeline.hpp"
#include "random_chains.hpp"

namespace {

using namespace galvaplan;
using bench::Example;
using bench::Quantile;
using model::Scenario;

constexpr int kCells = 200;
const char* const kExamples[] = {"straight", "turn90",         "uturn", "zigzag5",
                                 "obstacle", "narrow_chamber", "wall"};

// The nominal plan of each example (collocation, the default), made once.
const model::FieldSchedule& NominalPlan(const std::string& name) {
  static std::map<std::string, model::FieldSchedule> plans;
  auto it = plans.find(name);
  if (it == plans.end()) {
    const planners::PlanResult r = planners::Plan(Example(name));
    it = plans.emplace(name, r.schedule).first;
  }
  return it->second;
}

// The plan a controller follows: made on TrackingScenario with the controller's default reserve
// (control::DefaultReserve: the re-planner keeps back less turning authority), once.
const model::FieldSchedule& TrackedPlan(const std::string& name, const std::string& controller) {
  static std::map<std::string, model::FieldSchedule> plans;
  const bool replanning = controller == "receding-horizon";
  const std::string key = name + (replanning ? "/replanning" : "/tracking");
  auto it = plans.find(key);
  if (it == plans.end()) {
    const planners::PlanResult r = planners::Plan(
        control::TrackingScenario(Example(name), control::DefaultReserve(controller)));
    it = plans.emplace(key, r.schedule).first;
  }
  return it->second;
}

const Scenario& StoredExample(const std::string& name) {
  static std::map<std::string, Scenario> scenarios;
  auto it = scenarios.find(name);
  if (it == scenarios.end()) it = scenarios.emplace(name, Example(name)).first;
  return it->second;
}

control::ControllerFactory Factory(const std::string& controller, const std::string& example) {
  const bool tracked = controller == "tracking" || controller == "receding-horizon";
  const model::FieldSchedule* plan = controller == "point" ? nullptr
                                     : tracked             ? &TrackedPlan(example, controller)
                                                           : &NominalPlan(example);
  return control::MakeControllerFactory(controller, StoredExample(example), plan);
}

void Report(benchmark::State& state, const control::ClosedLoopSummary& s, double nominal) {
  state.counters["success"] = s.success_fraction;
  state.counters["ci_low"] = s.success_ci95[0];
  state.counters["ci_high"] = s.success_ci95[1];
  state.counters["median_s"] = s.completion_median;
  state.counters["nominal_s"] = nominal;
  state.counters["clipped"] = static_cast<double>(s.clipped_ticks) / s.cells;
  state.counters["ratio"] = nominal > 0.0 ? s.completion_median / nominal : 0.0;
  // The re-planner's solver over the run (ClosedLoopSummary::tally): the shares of its requests
  // that failed and that started from the default guess.
  if (const long requested = s.tally.Count("requested"); requested > 0) {
    const auto share = [&](const char* name) {
      return static_cast<double>(s.tally.Count(name)) / static_cast<double>(requested);
    };
    state.counters["replan_failed_share"] = share("failed");
    state.counters["replan_cold_share"] = share("cold_started");
  }
}

void BM_Reference(benchmark::State& state, const std::string& example,
                  const std::string& controller) {
  Scenario scenario = StoredExample(example);
  if (state.range(0) == 1) scenario.plant.sway = false;
  const double nominal = NominalPlan(example).Duration();
  control::ClosedLoopOptions o;
  o.cells = kCells;
  o.seed = 1;
  control::ClosedLoopSummary s;
  for (auto _ : state)
    s = control::RunClosedLoop(scenario, Factory(controller, example), o);
  Report(state, s, nominal);
  if (controller == "tracking" || controller == "receding-horizon") {
    state.counters["tracked_s"] = TrackedPlan(example, controller).Duration();
  }
}

// Every perturbation off, then the one named on.
Scenario Alone(const std::string& example, const std::string& perturbation) {
  Scenario s = Example(example);
  const model::PlantOptions reference = s.plant;
  model::PlantOptions& p = s.plant;
  p.sway = false;
  p.noise_magnitude = 0.0;
  p.mismatch_fraction = 0.0;
  p.start_error = 0.0;
  p.start_heading_error = 0.0;
  p.camera_latency = 0.0;
  p.position_noise = 0.0;
  p.angle_noise = 0.0;
  if (perturbation == "sway") {
    p.sway = true;
    p.noise_magnitude = reference.noise_magnitude;
  } else if (perturbation == "mismatch") {
    p.mismatch_fraction = reference.mismatch_fraction;
  } else if (perturbation == "start") {
    p.start_error = reference.start_error;
    p.start_heading_error = reference.start_heading_error;
  } else if (perturbation == "camera") {
    p.camera_latency = reference.camera_latency;
    p.position_noise = reference.position_noise;
    p.angle_noise = reference.angle_noise;
  }
  return s;
}

void BM_Perturbation(benchmark::State& state, const std::string& example,
                     const std::string& perturbation) {
  const Scenario scenario = Alone(example, perturbation);
  control::ClosedLoopOptions o;
  o.cells = kCells;
  o.seed = 1;
  control::ClosedLoopSummary s;
  for (auto _ : state)
    s = control::RunClosedLoop(scenario, Factory("open-loop", example), o);
  Report(state, s, NominalPlan(example).Duration());
}

// The reference condition with one of its perturbations pushed (the controllers issue's
// envelope): camera 30 Hz, latency 50 ms, mismatch ±20 %, response lag 300 ms, sway ×1.5.
Scenario Pushed(const std::string& example, const std::string& perturbation) {
  Scenario s = Example(example);
  if (perturbation == "camera30") s.plant.camera_rate = 30.0;
  if (perturbation == "latency50") s.plant.camera_latency = 0.050;
  if (perturbation == "mismatch20") s.plant.mismatch_fraction = 0.2;
  if (perturbation == "lag300") s.plant.response_lag = 0.3;
  if (perturbation == "sway1.5") s.plant.sway_amplitude = 1.5;
  return s;
}

void BM_Envelope(benchmark::State& state, const std::string& example,
                 const std::string& perturbation) {
  const Scenario scenario = Pushed(example, perturbation);
  control::ClosedLoopOptions o;
  o.cells = 50;
  o.seed = 1;
  control::ClosedLoopSummary s;
  for (auto _ : state)
    s = control::RunClosedLoop(scenario, Factory("receding-horizon", example), o);
  Report(state, s, NominalPlan(example).Duration());
  state.counters["collision"] = s.collision;
  state.counters["chamber"] = s.chamber;
  state.counters["timeout"] = s.timeout;
  state.counters["missed"] = s.missed_waypoint;
}

// A plan to follow, made as galvaplan track makes it: on the controller's default reserve, else
// half of it, else none (RelaxedReserves).
struct FollowedPlan {
  model::FieldSchedule schedule;
  control::TrackingReserve reserve;  // the first of RelaxedReserves to plan
  bool planned = false;
  bool relaxed = false;  // the default reserve found no plan
};

FollowedPlan PlanToFollow(const Scenario& s, const std::string& controller) {
  const control::RelaxedPlan p = control::PlanWithRelaxedReserves(
      s, control::DefaultReserve(controller),
      [](const Scenario& t, std::string& message) -> std::optional<model::FieldSchedule> {
        const planners::PlanResult r = planners::Plan(t);
        if (!r.summary.IsSuccess()) {
          message = r.summary.message;
          return std::nullopt;
        }
        return r.schedule;
      });
  FollowedPlan f;
  f.planned = p.schedule.has_value();
  if (f.planned) f.schedule = *p.schedule;
  f.reserve = p.reserve;
  f.relaxed = p.relaxed;
  return f;
}

// One random chain with its plans, made once for every controller.
struct Chain {
  int seed = 0;
  Scenario scenario;
  model::FieldSchedule nominal;
  FollowedPlan tracked;     // the tracker's (TrackingReserve{})
  FollowedPlan replanning;  // the re-planner's first plan (ReplanningReserve())
  bool planned = false;     // a nominal plan and both plans to follow
};

const std::vector<Chain>& Chains() {
  static const std::vector<Chain> chains = [] {
    std::vector<Chain> out;
    for (const Scenario& s : bench::RandomChains(40)) {
      Chain c;
      c.seed = static_cast<int>(out.size()) + 1;
      c.scenario = s;
      const planners::PlanResult nominal = planners::Plan(s);
      c.nominal = nominal.schedule;
      c.tracked = PlanToFollow(s, "tracking");
      c.replanning = PlanToFollow(s, "receding-horizon");
      c.planned = nominal.summary.IsSuccess() && c.tracked.planned && c.replanning.planned;
      out.push_back(std::move(c));
    }
    return out;
  }();
  return chains;
}

void BM_RandomChains(benchmark::State& state, const std::string& label) {
  // "receding-horizon-nominal-cell": the re-planner planning for the nominal cell, on the
  // tracker's reserve, its field aimed ahead of the axis.
  const bool nominal_cell = label == "receding-horizon-nominal-cell";
  const std::string controller = nominal_cell ? "receding-horizon" : label;
  const bool tracked = controller == "tracking" || controller == "receding-horizon";
  control::ClosedLoopOptions o;
  o.cells = controller == "receding-horizon" ? 10 : kCells;
  o.seed = 1;
  long cells = 0, succeeded = 0;
  int plan_failed = 0, relaxed = 0;
  double worst = 1.0;
  std::vector<double> ratios;
  for (auto _ : state) {
    for (const Chain& c : Chains()) {
      if (!c.planned) {
        ++plan_failed;
        continue;
      }
      // The re-planner for the nominal cell keeps the tracker's reserve too (and so neither its
      // own reserve nor its torque margin, which are for the cell as estimated).
      const FollowedPlan& followed =
          controller == "receding-horizon" && !nominal_cell ? c.replanning : c.tracked;
      control::ControllerSettings settings;
      settings.reserve = followed.reserve;
      settings.plan_with_estimated_cell = !nominal_cell;
      if (nominal_cell) {
        settings.follow_plans_field_side = false;
        settings.blind_field_along_route = false;
        settings.judge_margin_sigmas = 0.0;
      }
      relaxed += tracked && followed.relaxed ? 1 : 0;
      const model::FieldSchedule* plan = controller == "point" ? nullptr
                                         : tracked             ? &followed.schedule
                                                               : &c.nominal;
      // A cell still swimming at 10× the nominal plan has failed by any measure (the chains'
      // max_duration_s, the zigzag's 40 s, would spend most of the run on such cells).
      o.timeout = 10.0 * c.nominal.Duration();
      const control::ClosedLoopSummary s = control::RunClosedLoop(
          c.scenario, control::MakeControllerFactory(controller, c.scenario, plan, settings), o);
      cells += s.cells;
      succeeded += s.succeeded;
      worst = std::min(worst, s.success_fraction);
      if (s.succeeded > 0) ratios.push_back(s.completion_median / c.nominal.Duration());
      std::fprintf(stderr, "%s chain %d: %s; median / nominal %.2f\n", label.c_str(), c.seed,
                   s.BriefReport().c_str(), s.completion_median / c.nominal.Duration());
    }
  }
  const std::array<double, 2> ci = control::WilsonInterval(succeeded, cells);
  state.counters["success"] = cells > 0 ? static_cast<double>(succeeded) / cells : 0.0;
  state.counters["ci_low"] = ci[0];
  state.counters["ci_high"] = ci[1];
  state.counters["worst_chain"] = worst;
  state.counters["median_ratio"] = Quantile(ratios, 0.5);
  state.counters["plan_failed"] = plan_failed;
  state.counters["relaxed"] = relaxed;
}

// A waypoint never reached, so every cell swims the whole 10 s.
Scenario SpeedScenario() {
  return model::ParseScenario(R"(start: {x_um: 0, y_um: 0, heading_deg: 90}
waypoints: [{x_um: 0, y_um: -90000, radius_um: 25}]
max_duration_s: 10
)",
                              "speed");
}

// The receding-horizon controller's Update, timed tick by tick on one thread (10 cells of the
// reference condition), the ticks right after a re-plan's solve (which ran in BackgroundWork
// on the same core just before) apart from the rest.
void BM_RecedingHorizonUpdate(benchmark::State& state, const std::string& example,
                              bool concurrent_sides = true) {
  const Scenario& s = StoredExample(example);
  control::RecedingHorizonController::Options o;
  o.replanning.concurrent_sides = concurrent_sides;
  control::RecedingHorizonController rhc(s, TrackedPlan(example, "receding-horizon"), o);
  std::vector<double> after_solve, rest;
  for (auto _ : state) {
    after_solve.clear();
    rest.clear();
    for (int cell = 0; cell < 10; ++cell) {
      rhc.Reset(control::PlantContext(s));
      model::Plant plant(s, 8.0);
      plant.Reset(model::DrawPlantCell(s, 1, static_cast<std::uint64_t>(cell)), s.start_field);
      bool solved = false;
      for (int k = 0; k < 8000 && plant.status() == model::Plant::Status::kRunning; ++k) {
        const control::Measurement m = control::PlantMeasurement(plant);
        const long requested = rhc.counters().requested;
        const auto t0 = std::chrono::steady_clock::now();
        const model::FieldVector e = rhc.Update(m);
        const double us =
            std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0)
                .count();
        (solved ? after_solve : rest).push_back(us);
        solved = rhc.counters().requested != requested;  // BackgroundWork solves it now
        rhc.BackgroundWork();
        plant.Step(e);
      }
    }
  }
  std::vector<double> all = rest;
  all.insert(all.end(), after_solve.begin(), after_solve.end());
  state.counters["p50_us"] = Quantile(all, 0.5);
  state.counters["p99_us"] = Quantile(all, 0.99);
  state.counters["after_solve_p50_us"] = Quantile(after_solve, 0.5);
  state.counters["after_solve_p99_us"] = Quantile(after_solve, 0.99);
  state.counters["rest_p99_us"] = Quantile(rest, 0.99);
  state.counters["after_solve_share"] =
      static_cast<double>(after_solve.size()) / static_cast<double>(all.size());
}

// Threaded mode at a rig's pace: the loop ticks once per millisecond of wall time (it sleeps to
// the next tick), the solver runs in the controller's worker thread under its deadline, and
// each Update is timed (5 cells of the reference condition).
void BM_RecedingHorizonThreaded(benchmark::State& state, const std::string& example,
                                double warm_start_capture, bool concurrent_sides = true) {
  const Scenario& s = StoredExample(example);
  control::RecedingHorizonController::Options o;
  o.threaded = true;
  o.replanning.warm_start_capture = warm_start_capture;
  o.replanning.concurrent_sides = concurrent_sides;
  std::vector<double> us;
  std::vector<long> solves;  // the solve-time histogram of all cells
  long installed = 0, requested = 0, deadline = 0;
  for (auto _ : state) {
    us.clear();
    solves.clear();
    installed = requested = deadline = 0;
    for (int cell = 0; cell < 5; ++cell) {
      control::RecedingHorizonController rhc(s, TrackedPlan(example, "receding-horizon"), o);
      rhc.Reset(control::PlantContext(s));
      model::Plant plant(s, 8.0);
      plant.Reset(model::DrawPlantCell(s, 1, static_cast<std::uint64_t>(cell)), s.start_field);
      auto next = std::chrono::steady_clock::now();
      for (int k = 0; k < 8000 && plant.status() == model::Plant::Status::kRunning; ++k) {
        const control::Measurement m = control::PlantMeasurement(plant);
        const auto t0 = std::chrono::steady_clock::now();
        const model::FieldVector e = rhc.Update(m);
        us.push_back(
            std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0)
                .count());
        plant.Step(e);
        next += std::chrono::milliseconds(1);
        std::this_thread::sleep_until(next);
      }
      installed += rhc.counters().installed;
      requested += rhc.counters().requested;
      deadline += rhc.counters().deadline;
      rhc.AddSolveTimes(solves);
    }
  }
  state.counters["p50_us"] = Quantile(us, 0.5);
  state.counters["p99_us"] = Quantile(us, 0.99);
  state.counters["p999_us"] = Quantile(us, 0.999);
  state.counters["max_us"] = Quantile(us, 1.0);
  state.counters["installed_share"] =
      requested > 0 ? static_cast<double>(installed) / static_cast<double>(requested) : 0.0;
  state.counters["deadline_share"] =
      requested > 0 ? static_cast<double>(deadline) / static_cast<double>(requested) : 0.0;
  state.counters["replan_p50_ms"] = 1e3 * control::SolveTimeQuantile(solves, 0.5);
  state.counters["replan_p99_ms"] = 1e3 * control::SolveTimeQuantile(solves, 0.99);
}

void BM_PlantSpeed(benchmark::State& state) {
  const Scenario scenario = SpeedScenario();
  const model::FieldSchedule field(
      {{0.0, model::FieldVector(500, 0)}, {10.0, model::FieldVector(500, 0)}});
  control::ClosedLoopOptions o;
  o.cells = kCells;
  o.threads = 2;
  control::ClosedLoopSummary s;
  for (auto _ : state)
    s = control::RunClosedLoop(
        scenario, [&] { return std::make_unique<control::OpenLoopController>(field); }, o);
  state.counters["cells"] = s.cells;
  state.counters["simulated_s"] = static_cast<double>(s.ticks) * 1e-3;
  state.counters["timeouts"] = s.timeout;
}

void BM_PlantSpeedBaseline(benchmark::State& state) {
  const Scenario scenario = SpeedScenario();
  model::SimulationOptions so;
  so.duration = 10.0;
  so.output_interval = 1e-3;  // the plant judges every tick
  model::MonteCarloOptions mc;
  mc.cells = kCells;
  mc.threads = 2;
  long samples = 0;
  for (auto _ : state) {
    std::atomic<long> n{0};
    model::RunMonteCarlo(
        scenario.cell, model::FullDynamics::AtRest(0, 0, scenario.start.heading),
        model::FieldSchedule::Constant(model::FieldVector(500, 0)), so, mc,
        [&n](int, const model::CellOutcome& c) { n += static_cast<long>(c.result.times.size()); },
        {1e-3});
    samples = n.load();
  }
  state.counters["simulated_s"] = static_cast<double>(samples) * 1e-3;
}

void Register() {
  benchmark::RegisterBenchmark("BM_PlantSpeedBaseline", BM_PlantSpeedBaseline)
      ->Unit(benchmark::kMillisecond)
      ->Iterations(3);
  benchmark::RegisterBenchmark("BM_PlantSpeed", BM_PlantSpeed)
      ->Unit(benchmark::kMillisecond)
      ->Iterations(3);
  for (const char* example : kExamples) {
    for (const char* controller : {"open-loop", "point", "tracking", "receding-horizon"}) {
      benchmark::RegisterBenchmark(
          ("BM_Reference/" + std::string(example) + "/" + controller).c_str(),
          [example, controller](benchmark::State& s) { BM_Reference(s, example, controller); })
          ->Arg(0)
          ->Unit(benchmark::kMillisecond)
          ->Iterations(1);
    }
    benchmark::RegisterBenchmark(
        ("BM_NoSway/" + std::string(example) + "/tracking").c_str(),
        [example](benchmark::State& s) { BM_Reference(s, example, "tracking"); })
        ->Arg(1)
        ->Unit(benchmark::kMillisecond)
        ->Iterations(1);
  }
  for (const char* controller :
       {"open-loop", "point", "tracking", "receding-horizon", "receding-horizon-nominal-cell"}) {
    benchmark::RegisterBenchmark(
        ("BM_RandomChains/" + std::string(controller)).c_str(),
        [controller](benchmark::State& s) { BM_RandomChains(s, controller); })
        ->Unit(benchmark::kMillisecond)
        ->Iterations(1);
  }
  for (const char* example : {"turn90", "uturn", "obstacle"}) {
    benchmark::RegisterBenchmark(
        ("BM_RecedingHorizonUpdate/" + std::string(example)).c_str(),
        [example](benchmark::State& s) { BM_RecedingHorizonUpdate(s, example); })
        ->Unit(benchmark::kMillisecond)
        ->Iterations(1);
  }
  benchmark::RegisterBenchmark(
      "BM_RecedingHorizonUpdate/obstacle/sequential-sides",
      [](benchmark::State& s) { BM_RecedingHorizonUpdate(s, "obstacle", false); })
      ->Unit(benchmark::kMillisecond)
      ->Iterations(1);
  for (const char* example : {"turn90", "uturn", "obstacle"}) {
    benchmark::RegisterBenchmark(
        ("BM_RecedingHorizonThreaded/" + std::string(example)).c_str(),
        [example](benchmark::State& s) { BM_RecedingHorizonThreaded(s, example, 0.0); })
        ->Unit(benchmark::kMillisecond)
        ->Iterations(1);
    // The warm start let pass a disc by 100 µm (ReplanningProblem::Options::warm_start_capture).
    benchmark::RegisterBenchmark(
        ("BM_RecedingHorizonThreaded/" + std::string(example) + "/capture100").c_str(),
        [example](benchmark::State& s) { BM_RecedingHorizonThreaded(s, example, 100e-6); })
        ->Unit(benchmark::kMillisecond)
        ->Iterations(1);
  }
  benchmark::RegisterBenchmark(
      "BM_RecedingHorizonThreaded/obstacle/sequential-sides",
      [](benchmark::State& s) { BM_RecedingHorizonThreaded(s, "obstacle", 0.0, false); })
      ->Unit(benchmark::kMillisecond)
      ->Iterations(1);
  for (const char* example : {"straight", "turn90", "obstacle"}) {
    for (const char* perturbation : {"camera30", "latency50", "mismatch20", "lag300", "sway1.5"}) {
      benchmark::RegisterBenchmark(
          ("BM_Envelope/" + std::string(example) + "/" + perturbation).c_str(),
          [example, perturbation](benchmark::State& s) { BM_Envelope(s, example, perturbation); })
          ->Unit(benchmark::kMillisecond)
          ->Iterations(1);
    }
  }
  for (const char* example : kExamples) {
    for (const char* perturbation : {"sway", "mismatch", "start", "camera"}) {
      benchmark::RegisterBenchmark(
          ("BM_Perturbation/" + std::string(example) + "/" + perturbation).c_str(),
          [example, perturbation](benchmark::State& s) {
            BM_Perturbation(s, example, perturbation);
          })
          ->Unit(benchmark::kMillisecond)
          ->Iterations(1);
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  Register();
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
