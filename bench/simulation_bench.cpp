// Simulation speed at stated accuracy, against Boost.Odeint's runge_kutta_dopri5 on the same
// problem, in one run (the machine is shared: compare ratios, not absolute times).
//
// Problem: the Fig. 12 set-up — 3 s from rest, 4.1 V/cm along +X, heading 180° − 33.6457°.
// Accuracy: final-position error against dopri5 at 1e-14 (computed once, reported as the
// counter error_um). Counters: sim_s_per_s = simulated seconds per wall second.
// Run: build/bench/simulation_bench
#include <benchmark/benchmark.h>

#include <array>
#include <boost/numeric/odeint.hpp>
#include <cmath>
#include <numbers>

#include "galvaplan/model/integrators.hpp"
#include "galvaplan/model/monte_carlo.hpp"

namespace {

using namespace galvaplan::model;
namespace odeint = boost::numeric::odeint;

constexpr double kDuration = 3.0;
constexpr double kField = 410.0;  // V/m
const double kHeading = (180.0 - 33.6457) * std::numbers::pi / 180.0;

template <typename Dyn>
std::array<double, Dyn::kStateSize> OdeintSolve(const Dyn& dyn, double tol, std::size_t* steps) {
  using A = std::array<double, Dyn::kStateSize>;
  A x{};
  x[0] = 0.0;
  x[Dyn::kHeading] = kHeading;
  const FieldVector e(kField, 0.0);
  auto rhs = [&](const A& y, A& dy, double) {
    typename Dyn::State q;
    for (int i = 0; i < Dyn::kStateSize; ++i)
      q[i] = y[i];
    const auto d = dyn.Derivative(q, e);
    for (int i = 0; i < Dyn::kStateSize; ++i)
      dy[i] = d[i];
  };
  *steps =
      odeint::integrate_adaptive(odeint::make_controlled<odeint::runge_kutta_dopri5<A>>(tol, tol),
                                 rhs, x, 0.0, kDuration, 1e-6);
  return x;
}

template <typename Dyn>
const std::array<double, Dyn::kStateSize>& Reference() {
  static const auto ref = [] {
    std::size_t steps;
    return OdeintSolve(Dyn(CellParameters{}), 1e-14, &steps);
  }();
  return ref;
}

template <typename Dyn, typename V>
double ErrorMicrons(const V& x) {
  const auto& ref = Reference<Dyn>();
  return std::hypot(x[0] - ref[0], x[1] - ref[1]) * 1e6;
}

void Report(benchmark::State& state, double error_um, double steps) {
  state.counters["sim_s_per_s"] = benchmark::Counter(
      kDuration * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["error_um"] = error_um;
  state.counters["steps"] = steps;
}

void BM_Full_ExponentialIntegrator(benchmark::State& state) {
  const FullDynamics dyn{CellParameters{}};
  const ExponentialIntegrator sim(dyn, {static_cast<double>(state.range(0)) * 1e-3});
  const FieldSchedule field = FieldSchedule::Constant(FieldVector(kField, 0));
  SimulationOptions so;
  so.duration = kDuration;
  SimulationResult<FullDynamics::State> r;
  for (auto _ : state) {
    r = sim.Simulate(FullDynamics::AtRest(0, 0, kHeading), field, so);
    benchmark::DoNotOptimize(r.final_state);
  }
  Report(state, ErrorMicrons<FullDynamics>(r.final_state), static_cast<double>(r.steps));
}
BENCHMARK(BM_Full_ExponentialIntegrator)->Arg(5)->Arg(10)->Unit(benchmark::kMillisecond);

void BM_Full_OdeintDopri5(benchmark::State& state) {
  const FullDynamics dyn{CellParameters{}};
  const double tol = std::pow(10.0, -static_cast<double>(state.range(0)));
  std::array<double, 6> x{};
  std::size_t steps = 0;
  for (auto _ : state) {
    x = OdeintSolve(dyn, tol, &steps);
    benchmark::DoNotOptimize(x);
  }
  Report(state, ErrorMicrons<FullDynamics>(x), static_cast<double>(steps));
}
// The loosest tolerance already meets the ETD's accuracy: stiffness, not accuracy, sets its step.
BENCHMARK(BM_Full_OdeintDopri5)->Arg(6)->Unit(benchmark::kMillisecond);

void BM_Overdamped_AdaptiveIntegrator(benchmark::State& state) {
  const OverdampedDynamics dyn{CellParameters{}};
  AdaptiveIntegrator::Options o;
  o.relative_tolerance = std::pow(10.0, -static_cast<double>(state.range(0)));
  o.position_tolerance = o.heading_tolerance = o.relative_tolerance * 1e-2;
  const AdaptiveIntegrator sim(dyn, o);
  const FieldSchedule field = FieldSchedule::Constant(FieldVector(kField, 0));
  SimulationOptions so;
  so.duration = kDuration;
  SimulationResult<OverdampedDynamics::State> r;
  for (auto _ : state) {
    r = sim.Simulate({0, 0, kHeading}, field, so);
    benchmark::DoNotOptimize(r.final_state);
  }
  Report(state, ErrorMicrons<OverdampedDynamics>(r.final_state), static_cast<double>(r.steps));
}
BENCHMARK(BM_Overdamped_AdaptiveIntegrator)->Arg(8)->Unit(benchmark::kMicrosecond);

void BM_Overdamped_OdeintDopri5(benchmark::State& state) {
  const OverdampedDynamics dyn{CellParameters{}};
  const double tol = std::pow(10.0, -static_cast<double>(state.range(0)));
  std::array<double, 3> x{};
  std::size_t steps = 0;
  for (auto _ : state) {
    x = OdeintSolve(dyn, tol, &steps);
    benchmark::DoNotOptimize(x);
  }
  Report(state, ErrorMicrons<OverdampedDynamics>(x), static_cast<double>(steps));
}
BENCHMARK(BM_Overdamped_OdeintDopri5)->Arg(8)->Arg(9)->Unit(benchmark::kMicrosecond);

// Monte Carlo: the Fig. 8 set-up (8 s from 180°, sway and noise), 16 cells, 1 and 2 threads.
void BM_MonteCarloFigure8(benchmark::State& state) {
  SimulationOptions so;
  so.duration = 8.0;
  MonteCarloOptions mc;
  mc.cells = 16;
  mc.threads = static_cast<int>(state.range(0));
  for (auto _ : state) {
    auto cells = RunMonteCarlo(CellParameters{}, FullDynamics::AtRest(0, 0, std::numbers::pi),
                               FieldSchedule::Constant(FieldVector(500, 0)), so, mc);
    benchmark::DoNotOptimize(cells);
  }
  state.counters["trajectories_per_s"] = benchmark::Counter(
      16.0 * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_MonteCarloFigure8)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
