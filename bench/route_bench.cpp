// Long routes and re-planning (planners/pipeline.hpp, optimal_control/replanning.hpp).
//
// Routes: seeded random walks from (0, 0) heading 0 — steps U[300, 600] µm, turns U[−120°, 120°],
// discs of 30 µm, the examples' field bounds (5 V/cm, 0.5 V/cm, 25 V/cm/s), no chamber.
//
// BM_RandomWalk/<waypoints>: plan and verify `routes` routes with the default method and
//   options; counters success (fraction planned and verified), s_per_waypoint (wall time per
//   waypoint, all routes), duration_s (mean schedule length), windows (mean per route),
//   max_rss_mb (the process's peak resident set after the benchmark).
// BM_WindowVsWhole/<waypoints>: the same routes planned whole (horizon 0) and in the default
//   windows; counters ratio (Σ windowed durations / Σ whole, over the routes both verify),
//   both (routes both verify), whole_s, windowed_s (wall time per route).
// BM_Replan/<waypoints>/<routes>/<window>: see below.
// Run: build/bench/route_bench [--benchmark_filter=...]
#include <benchmark/benchmark.h>
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <numbers>
#include <random>
#include <string>

#include "galvaplan/model/integrators.hpp"
#include "galvaplan/model/random_route.hpp"
#include "galvaplan/model/route_judge.hpp"
#include "galvaplan/model/scenario.hpp"
#include "galvaplan/optimal_control/replanning.hpp"
#include "galvaplan/planners/pipeline.hpp"

namespace {

using namespace galvaplan;

model::Scenario RandomWalk(int waypoints, std::uint64_t seed) {
  model::RandomWalkOptions o;
  o.waypoints = waypoints;
  return model::RandomWalkRoute(o, seed);
}

double MaxRssMegabytes() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;
}

void BM_RandomWalk(benchmark::State& state) {
  const int waypoints = static_cast<int>(state.range(0));
  const int routes = static_cast<int>(state.range(1));
  int ok = 0;
  double wall = 0.0, duration = 0.0, windows = 0.0;
  for (auto _ : state) {
    ok = 0;
    wall = duration = windows = 0.0;
    for (int r = 0; r < routes; ++r) {
      const model::Scenario s = RandomWalk(waypoints, 1000 + static_cast<std::uint64_t>(r));
      const auto t0 = std::chrono::steady_clock::now();
      planners::PlanOptions options;
      if (const char* h = std::getenv("GALVAPLAN_BENCH_HORIZON"))
        options.horizon_waypoints = std::atoi(h);
      if (const char* c = std::getenv("GALVAPLAN_BENCH_COMMIT"))
        options.commit_waypoints = std::atoi(c);
      const planners::PlanResult p = planners::Plan(s, options);
      wall += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      if (p.summary.IsSuccess()) {
        ++ok;
        duration += p.summary.duration;
      }
      windows += p.summary.windows;
    }
  }
  state.counters["success"] = static_cast<double>(ok) / routes;
  state.counters["s_per_waypoint"] = wall / (routes * waypoints);
  state.counters["duration_s"] = ok > 0 ? duration / ok : 0.0;
  state.counters["windows"] = windows / routes;
  state.counters["max_rss_mb"] = MaxRssMegabytes();
}

void BM_WindowVsWhole(benchmark::State& state) {
  const int waypoints = static_cast<int>(state.range(0));
  const int routes = static_cast<int>(state.range(1));
  int both = 0;
  double whole_sum = 0.0, windowed_sum = 0.0, whole_wall = 0.0, windowed_wall = 0.0;
  for (auto _ : state) {
    for (int r = 0; r < routes; ++r) {
      const model::Scenario s = RandomWalk(waypoints, 1000 + static_cast<std::uint64_t>(r));
      planners::PlanOptions whole;
      whole.horizon_waypoints = 0;
      auto t0 = std::chrono::steady_clock::now();
      const planners::PlanResult a = planners::Plan(s, whole);
      whole_wall += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      planners::PlanOptions windowed;
      if (const char* h = std::getenv("GALVAPLAN_BENCH_HORIZON"))
        windowed.horizon_waypoints = std::atoi(h);
      if (const char* c = std::getenv("GALVAPLAN_BENCH_COMMIT"))
        windowed.commit_waypoints = std::atoi(c);
      if (windowed.horizon_waypoints >= waypoints) windowed.horizon_waypoints = waypoints - 1;
      t0 = std::chrono::steady_clock::now();
      const planners::PlanResult b = planners::Plan(s, windowed);
      windowed_wall += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      if (a.summary.IsSuccess() && b.summary.IsSuccess()) {
        ++both;
        whole_sum += a.summary.duration;
        windowed_sum += b.summary.duration;
      }
    }
  }
  state.counters["both"] = both;
  state.counters["ratio"] = whole_sum > 0.0 ? windowed_sum / whole_sum : 0.0;
  state.counters["whole_s"] = whole_wall / routes;
  state.counters["windowed_s"] = windowed_wall / routes;
}

// Re-planning from mid-route: each route is planned (default options), its schedule simulated on
// the overdamped model, and every 0.1 s the next `window` waypoints are re-planned from the
// plan's state with the field applied there fixed, warm-started by the ReplanningProblem's own
// previous solve (the first one by the route's plan, given to Seed). Counters: median_ms, p90_ms
// (wall time per re-plan), success (fraction verified), max_join (largest |E(0) − start field|
// [V/m], 0 when every schedule joins), iterations (mean).
void BM_Replan(benchmark::State& state) {
  const int waypoints = static_cast<int>(state.range(0));
  const int routes = static_cast<int>(state.range(1));
  const int window = static_cast<int>(state.range(2));
  std::vector<double> times;
  int ok = 0, solves = 0;
  long iterations = 0;
  double max_join = 0.0;
  for (auto _ : state) {
    for (int r = 0; r < routes; ++r) {
      const model::Scenario s = RandomWalk(waypoints, 2000 + static_cast<std::uint64_t>(r));
      const planners::PlanResult plan = planners::Plan(s);
      if (!plan.summary.IsSuccess()) continue;
      model::SimulationOptions so;
      so.duration = plan.schedule.Duration();
      so.output_interval = 1e-3;
      const auto path = model::AdaptiveIntegrator(model::OverdampedDynamics(s.cell))
                            .Simulate({s.start.x, s.start.y, s.start.heading}, plan.schedule, so);
      model::WaypointSequence reached(s.waypoints);
      optimal_control::ReplanningProblem problem(s);
      problem.Seed(0.0, plan.schedule);
      std::size_t fed = 0;
      for (double t = 0.1; t < plan.schedule.Duration() - 0.1; t += 0.1) {
        const auto i = static_cast<std::size_t>(std::lround(t / 1e-3));
        for (; fed <= i && fed < path.times.size(); ++fed)
          reached.Add(path.times[fed], model::PoseOf(path.states[fed]));
        if (reached.Complete()) break;
        const auto first = s.waypoints.begin() + static_cast<long>(reached.next());
        const std::vector<model::Waypoint> ahead(
            first, first + std::min<long>(window, s.waypoints.end() - first));
        optimal_control::StartState start;
        start.pose = model::PoseOf(path.states[i]);
        start.field = plan.schedule.FieldAt(path.times[i]);
        start.time = path.times[i];
        const auto result = problem.Solve(start, ahead);
        times.push_back(result.summary.solve_time);
        ++solves;
        iterations += result.summary.iterations;
        if (result.summary.IsSuccess()) {
          ++ok;
          max_join =
              std::max(max_join, (result.schedule.rows().front().field - *start.field).norm());
        }
      }
    }
  }
  std::sort(times.begin(), times.end());
  const auto at = [&](double q) {
    return times.empty() ? 0.0 : times[static_cast<std::size_t>(q * (times.size() - 1))];
  };
  state.counters["median_ms"] = 1e3 * at(0.5);
  state.counters["p90_ms"] = 1e3 * at(0.9);
  state.counters["success"] = solves > 0 ? static_cast<double>(ok) / solves : 0.0;
  state.counters["solves"] = solves;
  state.counters["iterations"] = solves > 0 ? static_cast<double>(iterations) / solves : 0.0;
  state.counters["max_join"] = max_join;
}

}  // namespace

BENCHMARK(BM_Replan)->Args({10, 20, 3})->Iterations(1)->Unit(benchmark::kSecond);
BENCHMARK(BM_RandomWalk)
    ->Args({10, 20})
    ->Args({20, 20})
    ->Args({50, 20})
    ->Args({100, 20})
    ->Args({1000, 1})
    ->Iterations(1)
    ->Unit(benchmark::kSecond);
BENCHMARK(BM_WindowVsWhole)->Args({10, 20})->Iterations(1)->Unit(benchmark::kSecond);

BENCHMARK_MAIN();
