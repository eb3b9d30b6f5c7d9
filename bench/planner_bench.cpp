// The kinodynamic planner over many seeds, and the pipeline's methods against each other.
//
//   BM_Planner/<planner>/<scenario>   success rate, time to the first (verified) solution and
//                                     schedule duration over GALVAPLAN_BENCH_SEEDS seeds (50);
//                                     rrt-rate-control: RRT with the field's rate as the control
//   BM_Pipeline/<scenario>            collocation alone against ompl+collocation: final
//                                     objective, Ipopt iterations, success from each guess
//   BM_DefaultMethod                  the default method on the zigzag, per seed: time <= 1 s?
//   BM_SstImprovement/<ms>            SST's schedule duration against its planning budget
//   BM_OmplRateLimit/<scenario>/<V/cm/s>  durations the planner finds at limits 5, 25, 100, ∞
//
// Every schedule counted as a success passed verification on the full model. Times are wall
// times on this machine; `time_ratio_to_collocation` compares with one collocation solve of the
// same scenario measured in the same process (the machines are shared and noisy).
// Run: build/bench/planner_bench [--benchmark_filter=...]; docs/performance.md has the figures.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "galvaplan/model/scenario_reader.hpp"
#include "galvaplan/model/units.hpp"
#include "galvaplan/optimal_control/collocation.hpp"
#include "galvaplan/planners/kinodynamic_planner.hpp"
#include "galvaplan/planners/pipeline.hpp"

namespace {

using galvaplan::model::Scenario;
using galvaplan::optimal_control::CollocationSolver;
using galvaplan::planners::KinodynamicPlanner;
using Algorithm = KinodynamicPlanner::Options::Algorithm;

const char* const kScenarios[] = {"straight", "turn90",         "uturn", "zigzag5",
                                  "obstacle", "narrow_chamber", "wall"};

int Seeds() {
  const char* env = std::getenv("GALVAPLAN_BENCH_SEEDS");
  return env ? std::max(1, std::atoi(env)) : 50;
}

Scenario Example(const std::string& name) {
  return galvaplan::model::ReadScenarioFile(std::string(GALVAPLAN_SOURCE_DIR) +
                                            "/examples/scenarios/" + name + ".yaml");
}

double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5)];
}

// One collocation solve from the default guess, cached per scenario: the in-process baseline.
const CollocationSolver::Result& Collocation(const std::string& name) {
  static std::map<std::string, CollocationSolver::Result> cache;
  auto it = cache.find(name);
  if (it == cache.end()) it = cache.emplace(name, CollocationSolver().Solve(Example(name))).first;
  return it->second;
}

// The planner over seeds 1..Seeds() with `options` (the seed set per run): the successes'
// wall times and schedule durations.
struct Survey {
  int seeds = 0;
  int solved = 0;
  int within_1s = 0;
  std::vector<double> times, durations;

  void Report(benchmark::State& state) const {
    state.counters["seeds"] = seeds;
    state.counters["success_rate"] = static_cast<double>(solved) / seeds;
    state.counters["within_1s_rate"] = static_cast<double>(within_1s) / seeds;
    state.counters["t_median_ms"] = Quantile(times, 0.5) * 1e3;
    state.counters["t_max_ms"] = Quantile(times, 1.0) * 1e3;
    state.counters["duration_median_s"] = Quantile(durations, 0.5);
    state.counters["duration_best_s"] = Quantile(durations, 0.0);
  }
};

Survey RunSeeds(benchmark::State& state, const Scenario& scenario,
                KinodynamicPlanner::Options options) {
  Survey survey;
  survey.seeds = Seeds();
  for (auto _ : state) {
    for (int seed = 1; seed <= survey.seeds; ++seed) {
      options.seed = static_cast<std::uint64_t>(seed);
      const auto r = KinodynamicPlanner(options).Plan(scenario);
      if (!r.summary.IsSuccess()) continue;
      ++survey.solved;
      survey.within_1s += r.summary.solve_time <= 1.0 ? 1 : 0;
      survey.times.push_back(r.summary.solve_time);
      survey.durations.push_back(r.summary.duration);
    }
  }
  return survey;
}

void BM_Planner(benchmark::State& state, Algorithm algorithm, const char* name,
                KinodynamicPlanner::Options::ControlMode control) {
  KinodynamicPlanner::Options o;
  o.algorithm = algorithm;
  o.control = control;
  o.time_limit = 5.0;
  const Survey survey = RunSeeds(state, Example(name), o);
  survey.Report(state);
  state.counters["time_ratio_to_collocation"] =
      Quantile(survey.times, 0.5) / Collocation(name).summary.solve_time;
}

void BM_Pipeline(benchmark::State& state, const char* name) {
  const Scenario scenario = Example(name);
  const auto& cold = Collocation(name);
  const CollocationSolver solver;
  std::vector<double> warm_objectives, warm_iterations, final_objectives;
  int planned = 0, warm_ok = 0, worse_than_cold = 0;
  const int seeds = Seeds();
  for (auto _ : state) {
    for (int seed = 1; seed <= seeds; ++seed) {
      KinodynamicPlanner::Options o;
      o.seed = static_cast<std::uint64_t>(seed);
      const auto p = KinodynamicPlanner(o).Plan(scenario);
      if (!p.summary.IsSuccess()) continue;
      ++planned;
      const auto warm = solver.Solve(scenario, &p.schedule);
      double best = p.summary.duration;
      if (warm.summary.IsSuccess()) {
        ++warm_ok;
        warm_objectives.push_back(galvaplan::planners::ScheduleObjective(scenario, warm.schedule));
        warm_iterations.push_back(warm.summary.iterations);
        best = std::min(best, galvaplan::planners::ScheduleObjective(scenario, warm.schedule));
      }
      if (cold.summary.IsSuccess()) {
        best = std::min(best, galvaplan::planners::ScheduleObjective(scenario, cold.schedule));
      }
      final_objectives.push_back(best);
      if (cold.summary.IsSuccess() &&
          best > galvaplan::planners::ScheduleObjective(scenario, cold.schedule) * (1 + 1e-9)) {
        ++worse_than_cold;
      }
    }
  }
  state.counters["seeds"] = seeds;
  state.counters["cold_success"] = cold.summary.IsSuccess() ? 1 : 0;
  state.counters["cold_objective"] =
      cold.summary.IsSuccess() ? galvaplan::planners::ScheduleObjective(scenario, cold.schedule)
                               : std::numeric_limits<double>::quiet_NaN();
  state.counters["cold_iterations"] = cold.summary.iterations;
  state.counters["ompl_success_rate"] = static_cast<double>(planned) / seeds;
  state.counters["warm_success_rate"] = planned ? static_cast<double>(warm_ok) / planned : 0.0;
  state.counters["warm_objective_median"] = Quantile(warm_objectives, 0.5);
  state.counters["warm_objective_min"] = Quantile(warm_objectives, 0.0);
  state.counters["warm_objective_max"] = Quantile(warm_objectives, 1.0);
  state.counters["warm_iterations_median"] = Quantile(warm_iterations, 0.5);
  state.counters["final_objective_median"] = Quantile(final_objectives, 0.5);
  state.counters["final_worse_than_cold"] = worse_than_cold;
}

// The default method (PlanOptions{}) on the zigzag, once per seed: the target is
// >= 99 % of seeds in <= 1 s. (Collocation does not use the seed; the runs measure the spread
// of wall times on this machine.)
void BM_DefaultMethod(benchmark::State& state) {
  const Scenario scenario = Example("zigzag5");
  std::vector<double> times;
  int solved = 0, within_1s = 0;
  const int seeds = Seeds();
  for (auto _ : state) {
    for (int seed = 1; seed <= seeds; ++seed) {
      galvaplan::planners::PlanOptions o;
      o.kinodynamic.seed = static_cast<std::uint64_t>(seed);
      const auto r = galvaplan::planners::Plan(scenario, o);
      if (!r.summary.IsSuccess()) continue;
      ++solved;
      within_1s += r.summary.solve_time <= 1.0 ? 1 : 0;
      times.push_back(r.summary.solve_time);
    }
  }
  state.counters["success_rate"] = static_cast<double>(solved) / seeds;
  state.counters["within_1s_rate"] = static_cast<double>(within_1s) / seeds;
  state.counters["t_median_ms"] = Quantile(times, 0.5) * 1e3;
  state.counters["t_max_ms"] = Quantile(times, 1.0) * 1e3;
}
BENCHMARK(BM_DefaultMethod)->Unit(benchmark::kSecond)->Iterations(1);

void BM_SstImprovement(benchmark::State& state) {
  KinodynamicPlanner::Options o;
  o.algorithm = Algorithm::kSST;
  o.time_limit = static_cast<double>(state.range(0)) * 1e-3;
  o.improve_until_time_limit = true;
  RunSeeds(state, Example("uturn"), o).Report(state);
}
BENCHMARK(BM_SstImprovement)
    ->Arg(250)
    ->Arg(500)
    ->Arg(1000)
    ->Arg(2000)
    ->Unit(benchmark::kSecond)
    ->Iterations(1);

void BM_OmplRateLimit(benchmark::State& state, const char* name, double limit_V_per_cm_per_s) {
  Scenario scenario = Example(name);
  if (limit_V_per_cm_per_s > 0.0) {
    scenario.field.max_rate = galvaplan::model::units::FromVoltsPerCentimetre(limit_V_per_cm_per_s);
  } else {
    scenario.field.max_rate.reset();
  }
  RunSeeds(state, scenario, KinodynamicPlanner::Options{}).Report(state);
}

const int kRegistered = [] {
  for (Algorithm a :
       {Algorithm::kRRT, Algorithm::kKPIECE1, Algorithm::kSST, Algorithm::kEST, Algorithm::kPDST}) {
    for (const char* s : kScenarios) {
      benchmark::RegisterBenchmark(
          (std::string("BM_Planner/") + galvaplan::planners::AlgorithmName(a) + "/" + s).c_str(),
          BM_Planner, a, s, KinodynamicPlanner::Options::ControlMode::kTargetField)
          ->Unit(benchmark::kSecond)
          ->Iterations(1);
    }
  }
  // The control as the field's rate instead of a target field (issue: which, and why).
  for (const char* s : kScenarios) {
    benchmark::RegisterBenchmark((std::string("BM_Planner/rrt-rate-control/") + s).c_str(),
                                 BM_Planner, Algorithm::kRRT, s,
                                 KinodynamicPlanner::Options::ControlMode::kFieldRate)
        ->Unit(benchmark::kSecond)
        ->Iterations(1);
  }
  for (const char* s : kScenarios) {
    benchmark::RegisterBenchmark((std::string("BM_Pipeline/") + s).c_str(), BM_Pipeline, s)
        ->Unit(benchmark::kSecond)
        ->Iterations(1);
  }
  for (const char* s : {"straight", "zigzag5"}) {
    for (double limit : {5.0, 25.0, 100.0, 0.0}) {
      const std::string label = limit > 0.0 ? std::to_string(static_cast<int>(limit)) : "unlimited";
      benchmark::RegisterBenchmark((std::string("BM_OmplRateLimit/") + s + "/" + label).c_str(),
                                   BM_OmplRateLimit, s, limit)
          ->Unit(benchmark::kSecond)
          ->Iterations(1);
    }
  }
  return 0;
}();

}  // namespace

BENCHMARK_MAIN();
