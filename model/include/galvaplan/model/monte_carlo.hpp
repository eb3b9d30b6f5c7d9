// Monte-Carlo simulation of many cells (Secs. 3.5 and 3.7): each cell sways with its own spiral
// phase and is perturbed by its own brown noise, and may have its own shape. Runs on all cores;
// cell i always gets the random streams StreamSeed(seed, i), so a run's results depend on the seed
// only, never on the number of threads or on scheduling.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "galvaplan/model/cell_parameters.hpp"
#include "galvaplan/model/field_schedule.hpp"
#include "galvaplan/model/integrators.hpp"
#include "galvaplan/model/simulation.hpp"
#include "galvaplan/model/sway.hpp"

namespace galvaplan::model {

/// Cell-to-cell variation of the shape (Sec. 3.7): 2L and 2R drawn from normal distributions
/// about the base cell, redrawn until 0 < l < R < L holds. Zero spreads keep the base shape.
struct ShapeVariation {
  double length_sd = 0.0;  ///< standard deviation of L [m]
  double width_sd = 0.0;   ///< standard deviation of R [m]
};

struct MonteCarloOptions {
  int cells = 10;          ///< number of cells, ≥ 1
  std::uint64_t seed = 1;  ///< the run's seed
  int threads = 0;         ///< worker threads; 0 = all cores
  bool sway = true;        ///< apply the spiral/noise sway of Sec. 3.5 (parameters below)
  SwayParameters sway_parameters;
  /// Each cell's spiral phase θ uniform in [0, 2π) (DrawSwayPhase); false: every cell has
  /// sway_parameters.phase (the paper's formula: 0), so the spiral is the same in every cell.
  bool random_phase = true;
  ShapeVariation shape;
  /// Called on the calling thread with (cells done, cells) about every 100 ms and once at the
  /// end, for a progress display (the library prints nothing itself); may be empty.
  std::function<void(int, int)> progress;

  /// Throws std::invalid_argument naming the option when invalid.
  void Validate() const;
};

struct CellOutcome {
  CellParameters parameters;  ///< the shape this cell had
  SimulationResult<FullDynamics::State> result;
};

/// Receives each cell's outcome as soon as it is simulated, in the worker thread that simulated
/// it (so it must be safe to call concurrently for different cells); `index` is the cell's.
using CellVisitor = std::function<void(int index, const CellOutcome& outcome)>;

/// Simulates `options.cells` cells with the full model from `start` under `schedule`, hands
/// each to `visit` and keeps none: memory does not grow with the number of cells.
void RunMonteCarlo(const CellParameters& base, const FullDynamics::State& start,
                   const FieldSchedule& schedule, const SimulationOptions& simulation,
                   const MonteCarloOptions& options, const CellVisitor& visit,
                   const ExponentialIntegrator::Options& integrator = {});

/// Simulates `options.cells` cells with the full model from `start` under `schedule` and returns
/// every outcome.
std::vector<CellOutcome> RunMonteCarlo(const CellParameters& base, const FullDynamics::State& start,
                                       const FieldSchedule& schedule,
                                       const SimulationOptions& simulation,
                                       const MonteCarloOptions& options,
                                       const ExponentialIntegrator::Options& integrator = {});

/// The spiral phase of cell `index` of a run with `seed`: uniform in [0, 2π).
double DrawSwayPhase(std::uint64_t seed, std::uint64_t index);

/// The parameters of cell `index` of a run with `seed` (its shape draw).
CellParameters DrawCellShape(const CellParameters& base, const ShapeVariation& variation,
                             std::uint64_t seed, std::uint64_t index);

}  // namespace galvaplan::model
