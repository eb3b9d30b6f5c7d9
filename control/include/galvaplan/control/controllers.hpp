// The controllers by name, for programs that choose one at run time (`galvaplan track`, the
// Python module): "open-loop", "point", "tracking", "receding-horizon".
#pragma once

#include <optional>
#include <string>

#include "galvaplan/control/closed_loop.hpp"
#include "galvaplan/control/tracking.hpp"
#include "galvaplan/model/field_schedule.hpp"
#include "galvaplan/model/scenario.hpp"

namespace galvaplan::control {

/// True for the four names above.
bool IsControllerName(const std::string& name);

/// The reserve the named controller's plan is made with by default: ReplanningReserve() for
/// receding-horizon (it re-plans for the cell as estimated), TrackingReserve{} for the others.
TrackingReserve DefaultReserve(const std::string& controller);

/// A factory of the named controller. `schedule` is the plan open-loop plays and tracking and
/// receding-horizon follow (made on TrackingScenario(scenario, reserve) for those two; empty
/// `reserve`: DefaultReserve(name)); point ignores it. `plan_with_sway` and
/// `plan_with_estimated_cell`: receding-horizon's options of those names; `judge_margin_sigmas` and
/// `return_to_missed`: the tracker's (TrackingController::Options), for tracking and
/// receding-horizon. `scenario` and `schedule` must outlive the controllers made. Throws
/// std::invalid_argument for an unknown name, a missing schedule or invalid options.
ControllerFactory MakeControllerFactory(const std::string& name, const model::Scenario& scenario,
                                        const model::FieldSchedule* schedule,
                                        const std::optional<TrackingReserve>& reserve = {},
                                        double replan_period = 0.1, bool plan_with_sway = true,
                                        double judge_margin_sigmas = 0.0,
                                        bool return_to_missed = true,
                                        bool plan_with_estimated_cell = true);

}  // namespace galvaplan::control
