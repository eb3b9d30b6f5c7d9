// Seeded random waypoint chains: scenarios no one tuned for, shared by the benchmarks.
//
// Chain `seed` (1, 2, …): three waypoints in the zigzag example's chamber and field, each leg
// 0.5–1.2 mm long on a bearing within ±2 rad (±115°) of the previous leg's, every waypoint at
// least 300 µm inside the chamber's walls, discs of 40 µm, no heading windows. Drawn with
// std::mt19937 from the seed alone, so a chain is the same on every machine and run.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "galvaplan/model/scenario.hpp"
#include "galvaplan/model/scenario_reader.hpp"

namespace galvaplan::bench {

inline std::vector<model::Scenario> RandomChains(int count) {
  const model::Scenario base = model::ReadScenarioFile(std::string(GALVAPLAN_SOURCE_DIR) +
                                                       "/examples/scenarios/zigzag5.yaml");
  std::vector<model::Scenario> scenarios;
  for (unsigned seed = 1; seed <= static_cast<unsigned>(count); ++seed) {
    model::Scenario s = base;
    s.waypoints.clear();
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> length(500e-6, 1200e-6), turn(-2.0, 2.0);
    Eigen::Vector2d at(0.0, 0.0);
    double direction = 0.0;
    int rejected = 0;  // in a row
    while (s.waypoints.size() < 3) {
      // A chain can corner itself: near the box's corner, heading out, no draw within ±2 rad
      // lands inside (seeds 202, 727, 2013, … would loop for ever). Such a chain starts again.
      // Seeds 1–40 never reject more than 161 draws in a row, so their chains are unchanged.
      if (rejected > 10000) {
        s.waypoints.clear();
        at.setZero();
        direction = 0.0;
        rejected = 0;
      }
      const double bearing = direction + turn(rng);
      const Eigen::Vector2d next =
          at + length(rng) * Eigen::Vector2d(std::cos(bearing), std::sin(bearing));
      if (next.x() < -700e-6 || next.x() > 4700e-6 || std::abs(next.y()) > 1700e-6) {
        ++rejected;
        continue;
      }
      rejected = 0;
      model::Waypoint w;
      w.position = next;
      w.radius = 40e-6;
      s.waypoints.push_back(w);
      at = next;
      direction = bearing;
    }
    scenarios.push_back(s);
  }
  return scenarios;
}

}  // namespace galvaplan::bench
