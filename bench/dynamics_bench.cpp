// Cost of one evaluation of the model, against the cost of the one sincos every evaluation
// needs (the baseline, run in the same process). Run: build/bench/dynamics_bench
#include <benchmark/benchmark.h>

#include <cmath>

#include "galvaplan/model/dynamics.hpp"

namespace {

using galvaplan::model::CellParameters;
using galvaplan::model::FieldVector;
using galvaplan::model::FullDynamics;
using galvaplan::model::OverdampedDynamics;

void BM_BaselineSinCos(benchmark::State& state) {
  double phi = 0.1;
  for (auto _ : state) {
    benchmark::DoNotOptimize(std::cos(phi) + std::sin(phi));
    phi += 1e-3;
  }
}
BENCHMARK(BM_BaselineSinCos);

void BM_OverdampedDerivative(benchmark::State& state) {
  const OverdampedDynamics dyn{CellParameters{}};
  OverdampedDynamics::State x(0, 0, 0.1);
  const FieldVector e(400.0, 300.0);
  for (auto _ : state) {
    benchmark::DoNotOptimize(dyn.Derivative(x, e));
    x[2] += 1e-3;
  }
}
BENCHMARK(BM_OverdampedDerivative);

void BM_OverdampedLinearize(benchmark::State& state) {
  const OverdampedDynamics dyn{CellParameters{}};
  OverdampedDynamics::State x(0, 0, 0.1), f;
  OverdampedDynamics::StateJacobian A;
  OverdampedDynamics::FieldJacobian B;
  const FieldVector e(400.0, 300.0);
  for (auto _ : state) {
    dyn.Linearize(x, e, &f, &A, &B);
    benchmark::DoNotOptimize(A);
    benchmark::DoNotOptimize(B);
    x[2] += 1e-3;
  }
}
BENCHMARK(BM_OverdampedLinearize);

void BM_FullDerivative(benchmark::State& state) {
  const FullDynamics dyn{CellParameters{}};
  FullDynamics::State q = FullDynamics::AtRest(0, 0, 0.1);
  const FieldVector e(400.0, 300.0);
  for (auto _ : state) {
    benchmark::DoNotOptimize(dyn.Derivative(q, e));
    q[4] += 1e-3;
  }
}
BENCHMARK(BM_FullDerivative);

}  // namespace

BENCHMARK_MAIN();
