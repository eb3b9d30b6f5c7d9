// What an oracle could do: the ceiling on the closed-loop figures of control_bench.
//
// BM_PerfectKnowledge/<example>: the same 200 cells of the reference condition as
// control_bench's BM_Reference (seed 1), each planned with perfect knowledge of its parameters,
// its start and its sway's phase (control/perfect_knowledge.hpp) and played open loop in its
// plant. Counters: success (the plant's judge: every waypoint in order, nothing touched),
// ci_low, ci_high (Wilson 95 %), planned (the share with a converged, verified plan),
// judge_disagrees (verified plans the plant's judge does not pass: heading windows, which the
// plant judges on the direction of travel over a sway period), median_ratio and p90_ratio (the
// oracle's plan duration over the nominal plan's, successful cells), nominal_s.
// BM_PerfectKnowledge/<example>/lag300: the same under a 300 ms response lag (control_bench's
// envelope), planned through it (straight, turn90, obstacle). The ratio is still over the
// lag-free nominal plan.
// BM_PerfectKnowledgeEscape/<example>: for every cell of the 200 the oracle found no plan for, a
// cross-entropy search over field schedules (knots every 50 ms, played in the plant, through
// the electrodes' limits) for the one that keeps the centre furthest from the chamber's walls
// over the first second — the check that "no plan" is the cell's doom, not the solver's:
// no_plan (cells), escapes (of them, a schedule found that keeps ≥ 1 µm from the walls).
// BM_AgainstOracle/<example>: the receding-horizon controller (as in control_bench's
// BM_Reference, its plan made on TrackingScenario, its field aimed ahead of the axis, its
// blind field the plan's and its judge on the discs' rims: follow_plans_field_side and
// blind_field_along_route off, judge_margin_sigmas 0) on the first 100 of those cells, measured
// against the oracle cell by cell: savable (cells the oracle takes through), success_savable,
// ci_low, ci_high (the controller's success among them, Wilson 95 %), saved_unplanned (cells the
// controller takes through that the oracle found no plan for: the oracle's solver, not the cell,
// was the limit), median_ratio (over cells both take through, the controller's completion over
// the oracle's plan), p90_ratio.
// Run: build/bench/perfect_knowledge_bench [--benchmark_filter=...]
#include <benchmark/benchmark.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <map>
#include <random>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "closed_loop_support.hpp"
#include "galvaplan/control/closed_loop.hpp"
#include "galvaplan/control/controllers.hpp"
#include "galvaplan/control/perfect_knowledge.hpp"
#include "galvaplan/control/tracking.hpp"
#include "galvaplan/model/plant.hpp"
#include "galvaplan/model/scenario_reader.hpp"
#include "galvaplan/planners/pipeline.hpp"

namespace {

using namespace galvaplan;
using bench::Example;
using bench::Quantile;
using model::Scenario;

constexpr int kCells = 200;
constexpr std::uint64_t kSeed = 1;  // control_bench's cells
const char* const kExamples[] = {"straight", "turn90",         "uturn", "zigzag5",
                                 "obstacle", "narrow_chamber", "wall"};

// The oracle on every cell, two threads taking cells in turn (each cell's result depends only
// on its index).
std::vector<control::PerfectKnowledgeResult> Oracle(const Scenario& s) {
  std::vector<control::PerfectKnowledgeResult> out(kCells);
  std::atomic<int> next{0};
  auto work = [&] {
    for (int i; (i = next.fetch_add(1)) < kCells;) {
      out[static_cast<std::size_t>(i)] = control::PlanWithPerfectKnowledge(
          s, model::DrawPlantCell(s, kSeed, static_cast<std::uint64_t>(i)));
    }
  };
  std::thread helper(work);
  work();
  helper.join();
  return out;
}

// The example, with a response lag [s] when `lag` > 0 (the envelope's: control_bench).
Scenario Lagged(const std::string& example, double lag) {
  Scenario s = Example(example);
  s.plant.response_lag = lag;
  return s;
}

// Oracle(Lagged(example, lag)), made once for every benchmark that asks.
const std::vector<control::PerfectKnowledgeResult>& OracleOf(const std::string& example,
                                                             double lag = 0.0) {
  static std::map<std::pair<std::string, double>, std::vector<control::PerfectKnowledgeResult>>
      results;
  const auto key = std::make_pair(example, lag);
  auto it = results.find(key);
  if (it == results.end()) it = results.emplace(key, Oracle(Lagged(example, lag))).first;
  return it->second;
}

void BM_PerfectKnowledge(benchmark::State& state, const std::string& example, double lag) {
  const Scenario s = Example(example);
  const double nominal = optimal_control::CollocationSolver().Solve(s).summary.duration;
  const std::vector<control::PerfectKnowledgeResult>* oracle = nullptr;
  for (auto _ : state)
    oracle = &OracleOf(example, lag);
  const std::vector<control::PerfectKnowledgeResult>& results = *oracle;
  long succeeded = 0, planned = 0, disagree = 0;
  std::vector<double> ratios;
  for (const auto& r : results) {
    const bool verified =
        r.planning == optimal_control::CollocationSolver::Summary::Termination::kSuccess;
    planned += verified ? 1 : 0;
    disagree += verified && !r.succeeded() ? 1 : 0;
    if (r.succeeded()) {
      ++succeeded;
      ratios.push_back(r.duration / nominal);
    }
  }
  const std::array<double, 2> ci = control::WilsonInterval(succeeded, kCells);
  state.counters["success"] = static_cast<double>(succeeded) / kCells;
  state.counters["ci_low"] = ci[0];
  state.counters["ci_high"] = ci[1];
  state.counters["planned"] = static_cast<double>(planned) / kCells;
  state.counters["judge_disagrees"] = static_cast<double>(disagree);
  state.counters["median_ratio"] = Quantile(ratios, 0.5);
  state.counters["p90_ratio"] = Quantile(ratios, 0.9);
  state.counters["nominal_s"] = nominal;
}

// The largest distance from the chamber's walls that `cell` can keep over [0, horizon], as far
// as a cross-entropy search finds: knots of (Ex, Ey) every 50 ms, linear in between, commanded
// to the plant (which applies them within the rate limit and E_max). Seeded by the cell index.
double BestWallDistance(const Scenario& s, const model::PlantCell& cell, std::uint64_t seed) {
  constexpr double kHorizon = 1.0, kKnot = 0.05, kVoltsPerCm = 100.0;
  constexpr int kPopulation = 150, kElite = 15, kRounds = 40;
  const int knots = static_cast<int>(std::ceil(kHorizon / kKnot)) + 1;
  const model::Chamber& ch = *s.chamber;
  model::Plant plant(s, kHorizon + 1.0);
  auto rollout = [&](const std::vector<double>& p) {
    plant.Reset(cell, s.start_field);
    double worst = INFINITY;
    while (plant.time() < kHorizon && plant.status() != model::Plant::Status::kChamber) {
      const double u = plant.time() / kKnot;
      const int k = std::min(static_cast<int>(u), knots - 2);
      const double f = u - k;
      const model::FieldVector e(((1 - f) * p[2 * k] + f * p[2 * k + 2]) * kVoltsPerCm,
                                 ((1 - f) * p[2 * k + 1] + f * p[2 * k + 3]) * kVoltsPerCm);
      plant.Step(e);
      const auto& q = plant.state();
      worst = std::min({worst, q[0] - ch.x_min, ch.x_max - q[0], q[1] - ch.y_min, ch.y_max - q[1]});
    }
    return worst;
  };
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal;
  std::vector<double> mean(2 * knots, 0.0), spread(2 * knots, 3.0);  // V/cm
  double best = -INFINITY;
  std::vector<std::pair<double, std::vector<double>>> population(kPopulation);
  for (int round = 0; round < kRounds; ++round) {
    for (auto& [score, p] : population) {
      p.resize(mean.size());
      for (std::size_t i = 0; i < p.size(); ++i)
        p[i] = mean[i] + spread[i] * normal(rng);
      score = rollout(p);
    }
    std::sort(population.begin(), population.end(),
              [](const auto& a, const auto& b) { return a.first > b.first; });
    best = std::max(best, population.front().first);
    for (std::size_t i = 0; i < mean.size(); ++i) {
      double m = 0.0, v = 0.0;
      for (int j = 0; j < kElite; ++j)
        m += population[j].second[i] / kElite;
      for (int j = 0; j < kElite; ++j)
        v += std::pow(population[j].second[i] - m, 2) / kElite;
      mean[i] = m;
      spread[i] = std::sqrt(v) + 0.05;
    }
  }
  return best;
}

void BM_PerfectKnowledgeEscape(benchmark::State& state, const std::string& example) {
  const Scenario s = Example(example);
  int no_plan = 0, escapes = 0;
  for (auto _ : state) {
    const std::vector<control::PerfectKnowledgeResult>& results = OracleOf(example);
    for (int i = 0; i < kCells; ++i) {
      if (results[static_cast<std::size_t>(i)].planning ==
          optimal_control::CollocationSolver::Summary::Termination::kSuccess)
        continue;
      ++no_plan;
      constexpr double kClear = 1e-6;
      const auto index = static_cast<std::uint64_t>(i);
      if (BestWallDistance(s, model::DrawPlantCell(s, kSeed, index), index) >= kClear) ++escapes;
    }
  }
  state.counters["no_plan"] = no_plan;
  state.counters["escapes"] = escapes;
}

void BM_AgainstOracle(benchmark::State& state, const std::string& example) {
  constexpr int kControlled = 100;  // the re-planner re-plans every 100 ms: 100 cells, as in
                                    // control_bench
  const Scenario s = Example(example);
  const planners::PlanResult plan =
      planners::Plan(control::TrackingScenario(s, control::DefaultReserve("receding-horizon")));
  const std::vector<control::PerfectKnowledgeResult>& oracle = OracleOf(example);
  std::vector<control::CellRecord> controlled;
  for (auto _ : state) {
    control::ClosedLoopOptions o;
    o.cells = kControlled;
    o.seed = kSeed;
    o.on_cell = [&](const control::CellRecord& r) { controlled.push_back(r); };
    // Its field aimed ahead of the axis, its blind field the plan's and its judge on the discs'
    // rims (follow_plans_field_side and blind_field_along_route off, judge_margin_sigmas 0):
    // the comparison in docs/control.md was measured so.
    control::ControllerSettings settings;
    settings.follow_plans_field_side = false;
    settings.blind_field_along_route = false;
    settings.judge_margin_sigmas = 0.0;
    control::RunClosedLoop(
        s, control::MakeControllerFactory("receding-horizon", s, &plan.schedule, settings), o);
  }
  long savable = 0, saved = 0, saved_unplanned = 0;
  std::vector<double> ratios;
  for (const control::CellRecord& r : controlled) {
    const control::PerfectKnowledgeResult& best = oracle[static_cast<std::size_t>(r.index)];
    const bool ok = r.outcome == control::Outcome::kSucceeded;
    if (best.succeeded()) {
      ++savable;
      saved += ok ? 1 : 0;
      if (ok) ratios.push_back(r.time / best.duration);
    } else if (ok && best.planning !=
                         optimal_control::CollocationSolver::Summary::Termination::kSuccess) {
      ++saved_unplanned;
    }
  }
  const std::array<double, 2> ci = control::WilsonInterval(saved, savable);
  state.counters["savable"] = static_cast<double>(savable);
  state.counters["success_savable"] = savable > 0 ? static_cast<double>(saved) / savable : 0.0;
  state.counters["ci_low"] = ci[0];
  state.counters["ci_high"] = ci[1];
  state.counters["saved_unplanned"] = static_cast<double>(saved_unplanned);
  state.counters["median_ratio"] = Quantile(ratios, 0.5);
  state.counters["p90_ratio"] = Quantile(ratios, 0.9);
}

void Register() {
  for (const char* example : kExamples) {
    benchmark::RegisterBenchmark(
        ("BM_PerfectKnowledge/" + std::string(example)).c_str(),
        [example](benchmark::State& s) { BM_PerfectKnowledge(s, example, 0.0); })
        ->Unit(benchmark::kMillisecond)
        ->Iterations(1);
  }
  // The ceiling of the envelope's response-lag column: the oracle plans through the lag.
  for (const char* example : {"straight", "turn90", "obstacle"}) {
    benchmark::RegisterBenchmark(
        ("BM_PerfectKnowledge/" + std::string(example) + "/lag300").c_str(),
        [example](benchmark::State& s) { BM_PerfectKnowledge(s, example, 0.3); })
        ->Unit(benchmark::kMillisecond)
        ->Iterations(1);
  }
  for (const char* example : kExamples) {
    benchmark::RegisterBenchmark(("BM_AgainstOracle/" + std::string(example)).c_str(),
                                 [example](benchmark::State& s) { BM_AgainstOracle(s, example); })
        ->Unit(benchmark::kMillisecond)
        ->Iterations(1);
  }
  benchmark::RegisterBenchmark(
      "BM_PerfectKnowledgeEscape/narrow_chamber",
      [](benchmark::State& s) { BM_PerfectKnowledgeEscape(s, "narrow_chamber"); })
      ->Unit(benchmark::kMillisecond)
      ->Iterations(1);
}

}  // namespace

int main(int argc, char** argv) {
  Register();
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
