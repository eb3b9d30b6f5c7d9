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

/// What MakeControllerFactory passes on to the controller it makes; each field is the option of
/// that name (empty optionals: the controller's own default). The tracker's options (the judge's
/// margin, the return to a missed waypoint, the estimator's prior) apply to tracking and to the
/// tracker inside receding-horizon; the rest to receding-horizon only.
struct ControllerSettings {
  /// The reserve the plan was made with (empty: DefaultReserve(name)).
  std::optional<TrackingReserve> reserve;
  double replan_period = 0.1;                    ///< RecedingHorizonController::Options [s]
  bool plan_with_sway = true;                    ///< RecedingHorizonController::Options
  bool plan_with_estimated_cell = true;          ///< RecedingHorizonController::Options
  std::optional<double> torque_margin;           ///< RecedingHorizonController::Options [σ]
  std::optional<double> obstacle_torque_margin;  ///< RecedingHorizonController::Options [σ]
  bool try_other_side = true;                    ///< RecedingHorizonController::Options::replanning
  double warm_start_capture = 0.0;  ///< RecedingHorizonController::Options::replanning [m]
  /// TrackingController::Options; empty: the controller's default (0 for the tracker, 3 for the
  /// receding-horizon controller's tracker: ReplanningTrackerOptions).
  std::optional<double> judge_margin_sigmas;
  bool return_to_missed = true;             ///< TrackingController::Options
  std::optional<double> lag_settling_time;  ///< TrackingController::Options [s]
  bool lag_aware_feedback = true;           ///< TrackingController::Options
  /// TrackingController::Options; empty: the controller's default (off for the tracker, on for
  /// the receding-horizon controller's tracker: ReplanningTrackerOptions).
  std::optional<bool> follow_plans_field_side;
  /// TrackingController::Options; empty: the controller's default (the tracker off, the
  /// receding-horizon controller's tracker on: ReplanningTrackerOptions).
  std::optional<bool> blind_field_along_route;
  /// TrackingController::Options and RecedingHorizonController::Options: the plan (and the
  /// re-plans) made through the plant's response lag.
  bool plan_with_lag = false;
  bool replan_from_acting_field = true;      ///< RecedingHorizonController::Options
  std::optional<double> torque_scale_sigma;  ///< StateEstimator::Options: the prior σ of k_τ
};

/// A factory of the named controller. `schedule` is the plan open-loop plays and tracking and
/// receding-horizon follow (made on TrackingScenario(scenario, reserve) for those two); point
/// ignores it. `scenario` and `schedule` must outlive the controllers made. Throws
/// std::invalid_argument for an unknown name, a missing schedule or invalid settings.
ControllerFactory MakeControllerFactory(const std::string& name, const model::Scenario& scenario,
                                        const model::FieldSchedule* schedule,
                                        const ControllerSettings& settings = {});

}  // namespace galvaplan::control
