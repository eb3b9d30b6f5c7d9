// The paper's numerical experiments as functions (Ogawa et al. 2006, Secs. 3.4–3.8).
//
// U-turn time (Sec. 3.6): a cell at rest at the origin with heading `from`, a constant field of
// magnitude |E| along +X from t = 0; the time at which its heading first reaches `to`, by the
// full model (Eq. 10). The paper's defaults: 5 V/cm, from 165° to 15°.
#pragma once

#include <optional>

#include "galvaplan/model/cell_parameters.hpp"
#include "galvaplan/model/integrators.hpp"

namespace galvaplan::model {

struct UTurnOptions {
  double max_time = 60.0;  ///< give up after this long [s]
  ExponentialIntegrator::Options integrator;
};

/// The U-turn time [s], or nothing if the heading does not reach `to` within max_time (e.g.
/// from exactly ±180°, an equilibrium). Angles in rad, |E| in V/m (> 0). Throws
/// std::invalid_argument on invalid input.
std::optional<double> UTurnTime(const CellParameters& params, double field_magnitude,
                                double from_heading, double to_heading,
                                const UTurnOptions& options = {});

}  // namespace galvaplan::model
