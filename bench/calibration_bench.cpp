// Calibration: six Fig. 12 tracks, fitted by each NLopt algorithm side by side.
//
// BM_Calibrate/<algorithm>: six 3.5 s tracks at 1 kHz in the Fig. 12 set-up (0.5 s without
// field, then a step to −X; three cells at 4.1 V/cm and three at 2.0 V/cm; the caption's six
// initial angles 58.9055°, 20.8729°, 22.6034°, 36.1584°, 29.3349°, 33.9990°), simulated on the full
// model (ETDRK4) of a cell with β +20 %, f0n −10 %, δ +10 % from Table 1, with 2 µm / 2° Gaussian
// noise (seed 1); fitting β, f0n, δ and the six initial poses from Table 1. Counters:
// evaluations, converged (1/0), the largest relative error of the three and each one, and their
// largest |error| / SE. Run: build/bench/calibration_bench
#include <benchmark/benchmark.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "galvaplan/calibration/calibration.hpp"
#include "galvaplan/model/field_schedule.hpp"
#include "galvaplan/model/integrators.hpp"

namespace {

using namespace galvaplan;

model::CellParameters Truth() {
  model::CellParameters c;
  c.beta *= 1.2;
  c.f0n *= 0.9;
  c.delta *= 1.1;
  return c;
}

const std::vector<calibration::Track>& Tracks() {
  static const std::vector<calibration::Track> tracks = [] {
    const double angles[6] = {58.9055, 20.8729, 22.6034, 36.1584, 29.3349, 33.9990};
    std::mt19937_64 rng(1);
    std::normal_distribution<double> g;
    const model::ExponentialIntegrator sim{model::FullDynamics(Truth())};
    std::vector<calibration::Track> out;
    for (int k = 0; k < 6; ++k) {
      const model::FieldVector e(k < 3 ? -410.0 : -200.0, 0.0);
      const model::FieldSchedule schedule({{0.0, {0, 0}}, {0.5, {0, 0}}, {0.5, e}, {3.5, e}});
      model::SimulationOptions so;
      so.duration = 3.5;
      so.output_interval = 1e-3;
      const auto run = sim.Simulate(
          model::FullDynamics::AtRest(0, 0, angles[k] * std::numbers::pi / 180), schedule, so);
      calibration::Track t;
      t.name = "cell" + std::to_string(k + 1);
      for (std::size_t i = 0; i < run.times.size(); ++i) {
        t.time.push_back(run.times[i]);
        t.position.emplace_back(run.states[i][0] + 2e-6 * g(rng), run.states[i][1] + 2e-6 * g(rng));
        t.body_angle.push_back(run.states[i][4] + 2.0 * std::numbers::pi / 180 * g(rng));
        t.field.push_back(schedule.FieldAt(run.times[i]));
      }
      out.push_back(t);
    }
    return out;
  }();
  return tracks;
}

void BM_Calibrate(benchmark::State& state, calibration::CalibrationOptions::Algorithm algorithm) {
  calibration::CalibrationOptions o;
  o.algorithm = algorithm;
  const std::vector<calibration::Track>& tracks = Tracks();
  calibration::CalibrationSummary s;
  for (auto _ : state)
    s = calibration::Calibrate(tracks, model::CellParameters{}, o);
  const model::CellParameters truth = Truth();
  const double values[3] = {truth.beta, truth.f0n, truth.delta};
  const char* names[3] = {"beta_err", "f0n_err", "delta_err"};
  double worst = 0.0, worst_se = 0.0;
  for (int a = 0; a < 3; ++a) {
    const double err = s.parameters[a].value - values[a];
    state.counters[names[a]] = err / values[a];
    worst = std::max(worst, std::abs(err / values[a]));
    worst_se = std::max(worst_se, std::abs(err) / s.parameters[a].std_error);
  }
  state.counters["max_rel_err"] = worst;
  state.counters["max_err_per_se"] = worst_se;
  state.counters["evaluations"] = s.evaluations;
  state.counters["converged"] = s.IsConverged() ? 1 : 0;
}

}  // namespace

BENCHMARK_CAPTURE(BM_Calibrate, lbfgs,
                  galvaplan::calibration::CalibrationOptions::Algorithm::kLbfgs)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);
BENCHMARK_CAPTURE(BM_Calibrate, slsqp,
                  galvaplan::calibration::CalibrationOptions::Algorithm::kSlsqp)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);
BENCHMARK_CAPTURE(BM_Calibrate, mma, galvaplan::calibration::CalibrationOptions::Algorithm::kMma)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK_CAPTURE(BM_Calibrate, bobyqa,
                  galvaplan::calibration::CalibrationOptions::Algorithm::kBobyqa)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

BENCHMARK_MAIN();
