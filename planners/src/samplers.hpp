// The samplers of the kinodynamic planner (private to planners/): states (uniform, with
// approach states of the current waypoint), controls (targets on the field's annulus, or rates),
// and the steering sampler that RRT, EST and PDST extend their trees with. kinodynamic_planner.hpp
// and docs/planning.md give the reasons.
#pragma once

#include "planning_space.hpp"

namespace galvaplan::planners::detail {

/// A random field: half the samples at E_max (where minimum time lives), half uniform in
/// magnitude on [min_field, max_field]; the direction uniform.
model::FieldVector RandomField(ompl::RNG& rng, double min_field, double max_field);

ob::StateSamplerPtr MakeStateSampler(const ob::StateSpace* space, PlanningContext* context);
oc::ControlSamplerPtr MakeControlSampler(const oc::ControlSpace* space, PlanningContext* context);
oc::DirectedControlSamplerPtr MakeSteeringSampler(const oc::SpaceInformation* si,
                                                  PlanningContext* context, unsigned candidates,
                                                  unsigned max_steps);

}  // namespace galvaplan::planners::detail
