#include "galvaplan/model/simulation.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace galvaplan::model {

void SimulationOptions::Validate() const {
  if (!std::isfinite(duration) || duration <= 0.0) {
    throw std::invalid_argument("simulation duration must be finite and > 0 s, got " +
                                std::to_string(duration));
  }
  if (!std::isfinite(output_interval) || output_interval < 0.0) {
    throw std::invalid_argument("simulation output_interval must be finite and >= 0 s");
  }
  if (!std::isfinite(event_time_tolerance) || event_time_tolerance <= 0.0) {
    throw std::invalid_argument("simulation event_time_tolerance must be finite and > 0 s");
  }
  for (std::size_t i = 0; i < events.size(); ++i) {
    const SimulationEvent& e = events[i];
    const bool ok = e.kind == SimulationEvent::Kind::kHeadingCrossing
                        ? std::isfinite(e.heading)
                        : e.point.allFinite() && std::isfinite(e.radius) && e.radius >= 0.0;
    if (!ok) throw std::invalid_argument("simulation event " + std::to_string(i) + " is invalid");
  }
}

}  // namespace galvaplan::model
