#include "galvaplan/model/random_route.hpp"

#include <cmath>
#include <random>
#include <stdexcept>

namespace galvaplan::model {

Scenario RandomWalkRoute(const RandomWalkOptions& o, std::uint64_t seed) {
  if (o.waypoints < 1 || !(o.min_step > 0.0) || !(o.max_step >= o.min_step) ||
      !(o.max_turn >= 0.0) || !(o.radius > 0.0)) {
    throw std::invalid_argument(
        "RandomWalkOptions: need waypoints >= 1, 0 < min_step <= max_step, max_turn >= 0, "
        "radius > 0");
  }
  std::mt19937_64 rng(seed);
  auto uniform = [&](double lo, double hi) {
    return lo + (hi - lo) * static_cast<double>(rng() >> 11) * 0x1.0p-53;
  };
  Scenario s;
  double x = 0.0, y = 0.0, heading = 0.0;
  for (int i = 0; i < o.waypoints; ++i) {
    heading += uniform(-o.max_turn, o.max_turn);
    const double step = uniform(o.min_step, o.max_step);
    x += step * std::cos(heading);
    y += step * std::sin(heading);
    Waypoint w;
    w.position = {x, y};
    w.radius = o.radius;
    s.waypoints.push_back(w);
  }
  return s;
}

}  // namespace galvaplan::model
