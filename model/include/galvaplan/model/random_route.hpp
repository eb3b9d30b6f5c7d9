// Seeded random routes, for benchmarks and statistical tests: a walk from the origin (heading 0)
// whose every step turns by U[−max_turn, max_turn] and goes U[min_step, max_step] forward; a
// disc of `radius` at each waypoint. The field bounds, cell and plant are the scenario defaults
// (Table 1, 5 V/cm, 0.5 V/cm, 25 V/cm/s); no chamber, no obstacles.
#pragma once

#include <cstdint>

#include "galvaplan/model/scenario.hpp"

namespace galvaplan::model {

struct RandomWalkOptions {
  int waypoints = 10;                    ///< ≥ 1
  double min_step = 300e-6;              ///< [m]
  double max_step = 600e-6;              ///< [m]
  double max_turn = 2.0943951023931953;  ///< [rad] (120°)
  double radius = 30e-6;                 ///< waypoint discs [m]
};

/// The route of `seed` (the same on every platform: 53-bit uniforms from std::mt19937_64).
/// Throws std::invalid_argument on invalid options.
Scenario RandomWalkRoute(const RandomWalkOptions& options, std::uint64_t seed);

}  // namespace galvaplan::model
