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
                                        const std::optional<TrackingReserve>& given_reserve,
                                        double replan_period, bool plan_with_sway,
                                        double judge_margin_sigmas, bool return_to_missed,
                                        bool plan_with_estimated_cell) {
  if (!IsControllerName(name)) {
    throw std::invalid_argument(
        "controller must be open-loop, point, tracking or receding-horizon, got '" +
        name.substr(0, 60) + "'");
  }
  if (name == "point") {
    return [] { return std::make_unique<PointAtWaypointController>(); };
  }
  if (schedule == nullptr) throw std::invalid_argument("controller " + name + ": no plan given");
  const TrackingReserve reserve = given_reserve.value_or(DefaultReserve(name));
  if (name == "open-loop") {
    return [schedule] { return std::make_unique<OpenLoopController>(*schedule); };
  }
  if (name == "tracking") {
    TrackingController::Options o;
    o.plan_cell = TrackingScenario(scenario, reserve).cell;
    o.judge_margin_sigmas = judge_margin_sigmas;
    o.return_to_missed = return_to_missed;
    o.Validate();
    return [schedule, o] { return std::make_unique<TrackingController>(*schedule, o); };
  }
  RecedingHorizonController::Options o;
  o.replan_period = replan_period;
  o.plan_with_sway = plan_with_sway;
  o.plan_with_estimated_cell = plan_with_estimated_cell;
  o.reserve = reserve;
  o.tracking.judge_margin_sigmas = judge_margin_sigmas;
  o.tracking.return_to_missed = return_to_missed;
  o.Validate();
  return [&scenario, schedule, o] {
    return std::make_unique<RecedingHorizonController>(scenario, *schedule, o);
  };
}

}  // namespace galvaplan::control
