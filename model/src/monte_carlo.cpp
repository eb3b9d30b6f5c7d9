#include "galvaplan/model/monte_carlo.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <mutex>
#include <numbers>
#include <random>
#include <stdexcept>
#include <thread>

namespace galvaplan::model {

void MonteCarloOptions::Validate() const {
  if (cells < 1 || cells > 10'000'000) {
    throw std::invalid_argument("Monte-Carlo cells must be in [1, 1e7], got " +
                                std::to_string(cells));
  }
  if (threads < 0 || threads > 1024) {
    throw std::invalid_argument("Monte-Carlo threads must be in [0, 1024]");
  }
  if (!std::isfinite(shape.length_sd) || shape.length_sd < 0.0 || !std::isfinite(shape.width_sd) ||
      shape.width_sd < 0.0) {
    throw std::invalid_argument("Monte-Carlo shape spreads must be finite and >= 0");
  }
  sway_parameters.Validate();
}

CellParameters DrawCellShape(const CellParameters& base, const ShapeVariation& variation,
                             std::uint64_t seed, std::uint64_t index) {
  if (variation.length_sd == 0.0 && variation.width_sd == 0.0) return base;
  std::mt19937_64 rng(StreamSeed(StreamSeed(seed, index), 0));
  std::normal_distribution<double> length(base.half_length, variation.length_sd);
  std::normal_distribution<double> width(base.half_width, variation.width_sd);
  for (int attempt = 0; attempt < 10000; ++attempt) {
    CellParameters p = base;
    p.half_length = variation.length_sd > 0.0 ? length(rng) : base.half_length;
    p.half_width = variation.width_sd > 0.0 ? width(rng) : base.half_width;
    if (p.IsValid()) return p;
  }
  throw std::invalid_argument("shape variation too wide: no valid cell (0 < l < R < L) drawn");
}

double DrawSwayPhase(std::uint64_t seed, std::uint64_t index) {
  std::mt19937_64 rng(StreamSeed(StreamSeed(seed, index), 2));
  return std::uniform_real_distribution<double>(0.0, 2.0 * std::numbers::pi)(rng);
}

void RunMonteCarlo(const CellParameters& base, const FullDynamics::State& start,
                   const FieldSchedule& schedule, const SimulationOptions& simulation,
                   const MonteCarloOptions& options, const CellVisitor& visit,
                   const ExponentialIntegrator::Options& integrator) {
  options.Validate();
  simulation.Validate();
  base.Validate();
  const int n = options.cells;
  const unsigned hw = std::max(1u, std::thread::hardware_concurrency());
  const int threads = std::min(n, options.threads > 0 ? options.threads : static_cast<int>(hw));

  std::atomic<int> next{0}, done{0};
  std::exception_ptr failure;
  std::mutex failure_mutex;
  auto work = [&] {
    CellOutcome cell;
    for (int i = next++; i < n; i = next++) {
      try {
        const auto index = static_cast<std::uint64_t>(i);
        cell.parameters = DrawCellShape(base, options.shape, options.seed, index);
        const ExponentialIntegrator sim(FullDynamics(cell.parameters), integrator);
        if (options.sway) {
          SwayParameters sway_parameters = options.sway_parameters;
          if (options.random_phase) sway_parameters.phase = DrawSwayPhase(options.seed, index);
          const SwayPath sway(sway_parameters, simulation.duration,
                              StreamSeed(StreamSeed(options.seed, index), 1));
          cell.result = sim.Simulate(start, schedule, simulation, &sway);
        } else {
          cell.result = sim.Simulate(start, schedule, simulation);
        }
        visit(i, cell);
      } catch (...) {
        std::lock_guard lock(failure_mutex);
        if (!failure) failure = std::current_exception();
      }
      ++done;
    }
  };

  const bool report = static_cast<bool>(options.progress);
  std::vector<std::thread> pool;
  for (int k = 1; k < threads; ++k)
    pool.emplace_back(work);
  if (report) {
    // The calling thread reports; the pool does the work.
    if (threads == 1) pool.emplace_back(work);
    while (done.load() < n) {
      options.progress(done.load(), n);
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    options.progress(n, n);
  } else {
    work();
  }
  for (std::thread& t : pool)
    t.join();
  if (failure) std::rethrow_exception(failure);
}

std::vector<CellOutcome> RunMonteCarlo(const CellParameters& base, const FullDynamics::State& start,
                                       const FieldSchedule& schedule,
                                       const SimulationOptions& simulation,
                                       const MonteCarloOptions& options,
                                       const ExponentialIntegrator::Options& integrator) {
  options.Validate();  // before sizing the outcomes by options.cells
  std::vector<CellOutcome> out(static_cast<std::size_t>(options.cells));
  RunMonteCarlo(
      base, start, schedule, simulation, options,
      [&out](int index, const CellOutcome& cell) { out[static_cast<std::size_t>(index)] = cell; },
      integrator);
  return out;
}

}  // namespace galvaplan::model
