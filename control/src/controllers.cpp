#include "galvaplan/control/controllers.hpp"

#include <memory>
#include <stdexcept>

#include "galvaplan/control/baselines.hpp"
#include "galvaplan/control/receding_horizon.hpp"

namespace galvaplan::control {

bool IsControllerName(const std::string& name) {
  return name == "open-loop" || name == "point" || name == "tracking" || name == "receding-horizon";
}

TrackingReserve DefaultReserve(const std::string& controller) {
  return controller == "receding-horizon" ? ReplanningReserve() : TrackingReserve{};
}

ControllerFactory MakeControllerFactory(const std::string& name, const model::Scenario& scenario,
                                        const model::FieldSchedule* schedule,
                                        const ControllerSettings& settings) {
  if (!IsControllerName(name)) {
    throw std::invalid_argument(
        "controller must be open-loop, point, tracking or receding-horizon, got '" +
        name.substr(0, 60) + "'");
  }
  if (name == "point") {
    return [] { return std::make_unique<PointAtWaypointController>(); };
  }
  if (schedule == nullptr) throw std::invalid_argument("controller " + name + ": no plan given");
  const TrackingReserve reserve = settings.reserve.value_or(DefaultReserve(name));
  if (name == "open-loop") {
    return [schedule] { return std::make_unique<OpenLoopController>(*schedule); };
  }
  TrackingController::Options tracking =
      name == "tracking" ? TrackingController::Options{} : ReplanningTrackerOptions();
  if (settings.judge_margin_sigmas) tracking.judge_margin_sigmas = *settings.judge_margin_sigmas;
  tracking.return_to_missed = settings.return_to_missed;
  if (settings.lag_settling_time) tracking.lag_settling_time = *settings.lag_settling_time;
  tracking.plan_with_lag = settings.plan_with_lag;
  tracking.lag_aware_feedback = settings.lag_aware_feedback;
  if (settings.follow_plans_field_side) {
    tracking.follow_plans_field_side = *settings.follow_plans_field_side;
  }
  if (settings.blind_field_along_route) {
    tracking.blind_field_along_route = *settings.blind_field_along_route;
  }
  if (settings.torque_scale_sigma) {
    tracking.estimator.torque_scale_sigma = *settings.torque_scale_sigma;
  }
  if (name == "tracking") {
    tracking.plan_cell = TrackingScenario(scenario, reserve).cell;
    tracking.Validate();
    return
        [schedule, tracking] { return std::make_unique<TrackingController>(*schedule, tracking); };
  }
  RecedingHorizonController::Options o;
  o.replan_period = settings.replan_period;
  o.plan_with_sway = settings.plan_with_sway;
  o.plan_with_estimated_cell = settings.plan_with_estimated_cell;
  o.plan_with_lag = settings.plan_with_lag;
  o.replan_from_acting_field = settings.replan_from_acting_field;
  if (settings.torque_margin) o.torque_margin = *settings.torque_margin;
  if (settings.obstacle_torque_margin) o.obstacle_torque_margin = *settings.obstacle_torque_margin;
  o.replanning.try_other_side = settings.try_other_side;
  o.replanning.warm_start_capture = settings.warm_start_capture;
  o.reserve = reserve;
  o.tracking = tracking;
  o.Validate();
  return [&scenario, schedule, o] {
    return std::make_unique<RecedingHorizonController>(scenario, *schedule, o);
  };
}

}  // namespace galvaplan::control
