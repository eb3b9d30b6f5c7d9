#include "galvaplan/model/experiments.hpp"

#include <cmath>
#include <stdexcept>

namespace galvaplan::model {

std::optional<double> UTurnTime(const CellParameters& params, double field_magnitude,
                                double from_heading, double to_heading,
                                const UTurnOptions& options) {
  if (!std::isfinite(field_magnitude) || field_magnitude <= 0.0) {
    throw std::invalid_argument("U-turn: the field magnitude must be finite and > 0");
  }
  if (!std::isfinite(from_heading) || !std::isfinite(to_heading)) {
    throw std::invalid_argument("U-turn: headings must be finite");
  }
  if (!std::isfinite(options.max_time) || options.max_time <= 0.0) {
    throw std::invalid_argument("U-turn: max_time must be finite and > 0");
  }
  const ExponentialIntegrator sim(FullDynamics(params), options.integrator);
  SimulationOptions so;
  so.duration = options.max_time;
  so.events.push_back(SimulationEvent::HeadingCrossing(to_heading, /*terminal=*/true));
  const auto r = sim.Simulate(FullDynamics::AtRest(0.0, 0.0, from_heading),
                              FieldSchedule::Constant(FieldVector(field_magnitude, 0.0)), so);
  if (!r.stopped_by_event) return std::nullopt;
  return r.final_time;
}

}  // namespace galvaplan::model
