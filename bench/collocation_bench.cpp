// Collocation: solve time and Ipopt iterations against the mesh size, exact against
// limited-memory Hessians, trapezoidal against Hermite–Simpson, and each example scenario from
// the default guess. Every solve is verified on the full model (counter verified = 1).
// Run: build/bench/collocation_bench
#include <benchmark/benchmark.h>

#include <algorithm>
#include <string>
#include <vector>

#include "galvaplan/model/scenario_reader.hpp"
#include "galvaplan/optimal_control/collocation.hpp"
#include "random_chains.hpp"

namespace {

using galvaplan::optimal_control::CollocationSolver;
using Options = CollocationSolver::Options;

galvaplan::model::Scenario Example(const std::string& name) {
  return galvaplan::model::ReadScenarioFile(std::string(GALVAPLAN_SOURCE_DIR) +
                                            "/examples/scenarios/" + name);
}

void Run(benchmark::State& state, const galvaplan::model::Scenario& scenario, const Options& o) {
  const CollocationSolver solver(o);
  CollocationSolver::Result r;
  for (auto _ : state) {
    r = solver.Solve(scenario);
    benchmark::DoNotOptimize(r.summary.objective);
  }
  state.counters["iterations"] = r.summary.iterations;
  state.counters["ms_per_iteration"] =
      r.summary.iterations > 0 ? 1e3 * r.summary.solve_time / r.summary.iterations : 0.0;
  state.counters["solves"] = r.summary.solves;
  state.counters["duration_s"] = r.summary.duration;
  state.counters["verified"] = r.verification.passed ? 1 : 0;
  state.counters["max_miss_um"] = r.verification.max_miss * 1e6;
  state.counters["kkt_factorizations"] = r.summary.kkt_factorizations;
  state.counters["kkt_fallbacks"] = r.summary.kkt_fallbacks;
}

// Mesh size: one leg (the U-turn), 25 → 800 intervals, no refinement, up to 3000 iterations.
Options MeshSizeOptions(const benchmark::State& state) {
  Options o;
  o.intervals_per_leg = static_cast<int>(state.range(0));
  o.max_refinements = 0;
  // From the straight legs N ≥ 400 needed more than the default 300 iterations (383 and 516);
  // the limited-memory Hessian 1,643 at N = 400.
  o.max_iterations = 3000;
  return o;
}
void BM_MeshSize(benchmark::State& state) {
  Run(state, Example("uturn.yaml"), MeshSizeOptions(state));
}
BENCHMARK(BM_MeshSize)
    ->Arg(25)
    ->Arg(50)
    ->Arg(100)
    ->Arg(200)
    ->Arg(400)
    ->Arg(800)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

// Exact against limited-memory Hessian on the same problems: every example from the default
// guess at 20 (the default), 50 and 100 intervals per leg (BM_Hessian/<name>_<exact|lbfgs>/N).
// Newton's iteration count hardly depends on the mesh; the quasi-Newton's grows with it.
void BM_Hessian(benchmark::State& state, const std::string& file, bool exact) {
  Options o;
  o.hessian = exact ? Options::Hessian::kExact : Options::Hessian::kLimitedMemory;
  o.intervals_per_leg = static_cast<int>(state.range(0));
  o.max_iterations = 3000;
  Run(state, Example(file), o);
}
const bool kHessiansRegistered = [] {
  for (const char* name :
       {"straight", "turn90", "uturn", "zigzag5", "obstacle", "narrow_chamber", "wall"}) {
    for (const bool exact : {true, false}) {
      benchmark::RegisterBenchmark(
          ("BM_Hessian/" + std::string(name) + (exact ? "_exact" : "_lbfgs")).c_str(), BM_Hessian,
          std::string(name) + ".yaml", exact)
          ->Arg(20)
          ->Arg(50)
          ->Arg(100)
          ->Unit(benchmark::kMillisecond)
          ->Iterations(1);
    }
  }
  return true;
}();

// The mesh-size problem with Ipopt's limited-memory Hessian, against BM_MeshSize's exact one
// in the same process, 25 → 400 intervals (at 800 it did not converge in 5000 iterations;
// exact: 71).
void BM_MeshSizeLimitedMemory(benchmark::State& state) {
  Options o = MeshSizeOptions(state);
  o.hessian = Options::Hessian::kLimitedMemory;
  Run(state, Example("uturn.yaml"), o);
}
BENCHMARK(BM_MeshSizeLimitedMemory)
    ->Arg(25)
    ->Arg(50)
    ->Arg(100)
    ->Arg(200)
    ->Arg(400)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

// Trapezoidal against Hermite–Simpson at the same mesh (both verified or not).
void BM_Scheme(benchmark::State& state, const char* scenario, bool hermite_simpson, int n) {
  Options o;
  o.scheme = hermite_simpson ? Options::Scheme::kHermiteSimpson : Options::Scheme::kTrapezoidal;
  o.intervals_per_leg = n;
  Run(state, Example(scenario), o);
}
BENCHMARK_CAPTURE(BM_Scheme, zigzag5_trapezoidal_20, "zigzag5.yaml", false, 20)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK_CAPTURE(BM_Scheme, zigzag5_hermite_simpson_20, "zigzag5.yaml", true, 20)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK_CAPTURE(BM_Scheme, zigzag5_trapezoidal_10, "zigzag5.yaml", false, 10)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK_CAPTURE(BM_Scheme, zigzag5_hermite_simpson_10, "zigzag5.yaml", true, 10)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

// Every example from the default guess with the default options (BM_Example/<name>); the same
// from the straight legs (BM_ExampleStraight/<name>, the default guess until the steered one);
// and with Debian's MUMPS instead of galvaplan's LDLᵀ for Ipopt's KKT systems
// (BM_ExampleMumps/<name>): the baseline of the linear-solver comparison, in the same process
// (docs/performance.md).
void BM_Example(benchmark::State& state, const std::string& file, Options::LinearSolver solver,
                Options::InitialGuess guess) {
  Options o;
  o.linear_solver = solver;
  o.initial_guess = guess;
  Run(state, Example(file), o);
}
const bool kExamplesRegistered = [] {
  for (const char* name :
       {"straight", "turn90", "uturn", "zigzag5", "obstacle", "narrow_chamber", "wall"}) {
    const std::string file = std::string(name) + ".yaml";
    struct Variant {
      const char* prefix;
      Options::LinearSolver solver;
      Options::InitialGuess guess;
    };
    for (const Variant& v : {Variant{"BM_Example/", Options::LinearSolver::kSparseLdlt,
                                     Options::InitialGuess::kSteered},
                             Variant{"BM_ExampleMumps/", Options::LinearSolver::kMumps,
                                     Options::InitialGuess::kSteered},
                             Variant{"BM_ExampleStraight/", Options::LinearSolver::kSparseLdlt,
                                     Options::InitialGuess::kStraightLegs}}) {
      benchmark::RegisterBenchmark((v.prefix + std::string(name)).c_str(), BM_Example, file,
                                   v.solver, v.guess)
          ->Unit(benchmark::kMillisecond)
          ->Iterations(3);
    }
  }
  return true;
}();

// Ipopt's barrier strategy on scenarios no one tuned for: 20 seeded random three-waypoint chains
// in the zigzag's chamber (legs 0.5–1.2 mm, bearings within ±115° of the previous leg, discs of
// 40 µm). Arg 0: Ipopt's adaptive barrier (the default until the LDLᵀ); arg k > 0: monotone from
// mu_init = 10^−k. Counters: verified of 20, total and largest iterations, total solve time,
// the sum of the schedules' durations.
using galvaplan::bench::RandomChains;

// Solves every scenario; counters: verified, total and largest iterations, total solve time,
// the sum of the verified schedules' durations.
void RunAll(benchmark::State& state, const std::vector<galvaplan::model::Scenario>& scenarios,
            const Options& o) {
  const CollocationSolver solver(o);
  int verified = 0, iterations = 0, largest = 0;
  double seconds = 0.0, durations = 0.0;
  for (auto _ : state) {
    verified = iterations = largest = 0;
    seconds = durations = 0.0;
    for (const auto& s : scenarios) {
      const CollocationSolver::Result r = solver.Solve(s);
      verified += r.summary.IsSuccess() ? 1 : 0;
      iterations += r.summary.iterations;
      largest = std::max(largest, r.summary.iterations);
      seconds += r.summary.solve_time;
      durations += r.summary.IsSuccess() ? r.summary.duration : 0.0;
    }
  }
  state.counters["verified"] = verified;
  state.counters["iterations"] = iterations;
  state.counters["largest_iterations"] = largest;
  state.counters["solve_ms"] = 1e3 * seconds;
  state.counters["sum_duration_s"] = durations;
}

void BM_Strategy(benchmark::State& state) {
  const std::vector<galvaplan::model::Scenario> scenarios = RandomChains(20);
  Options o;
  if (state.range(0) > 0) {
    o.ipopt_options = {{"mu_strategy", "monotone"},
                       {"mu_init", "1e-" + std::to_string(state.range(0))}};
  } else {
    o.ipopt_options = {{"mu_strategy", "adaptive"}};
  }
  RunAll(state, scenarios, o);
}
BENCHMARK(BM_Strategy)
    ->Arg(0)
    ->Arg(1)
    ->Arg(2)
    ->Arg(3)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

// The initial guess: straight legs (arg 0) against the steered law (arg 1), on the seven
// examples' free-space four (straight, turn90, uturn, zigzag5; BM_Example and BM_ExampleStraight
// compare all seven one by one) and on 40 random chains as BM_Strategy's. Counters as
// BM_Strategy.
void BM_Guess(benchmark::State& state, bool chains) {
  std::vector<galvaplan::model::Scenario> scenarios;
  if (chains) {
    scenarios = RandomChains(40);
  } else {
    for (const char* name : {"straight.yaml", "turn90.yaml", "uturn.yaml", "zigzag5.yaml"})
      scenarios.push_back(Example(name));
  }
  Options o;
  o.initial_guess =
      state.range(0) == 1 ? Options::InitialGuess::kSteered : Options::InitialGuess::kStraightLegs;
  RunAll(state, scenarios, o);
}
BENCHMARK_CAPTURE(BM_Guess, free_examples, false)
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK_CAPTURE(BM_Guess, random_chains, true)
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

// The price of the field-rate limit: minimum-time durations at 5, 25, 100 V/cm/s and unlimited.
void BM_RateLimit(benchmark::State& state, const char* scenario) {
  galvaplan::model::Scenario s = Example(scenario);
  if (state.range(0) > 0) {
    s.field.max_rate = 100.0 * static_cast<double>(state.range(0));  // V/cm/s → V/m/s
  } else {
    s.field.max_rate.reset();
  }
  Run(state, s, Options{});
}
BENCHMARK_CAPTURE(BM_RateLimit, straight, "straight.yaml")
    ->Arg(5)
    ->Arg(25)
    ->Arg(100)
    ->Arg(0)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK_CAPTURE(BM_RateLimit, turn90, "turn90.yaml")
    ->Arg(5)
    ->Arg(25)
    ->Arg(100)
    ->Arg(0)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK_CAPTURE(BM_RateLimit, uturn, "uturn.yaml")
    ->Arg(5)
    ->Arg(25)
    ->Arg(100)
    ->Arg(0)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK_CAPTURE(BM_RateLimit, zigzag5, "zigzag5.yaml")
    ->Arg(5)
    ->Arg(25)
    ->Arg(100)
    ->Arg(0)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
