#include "galvaplan/control/baselines.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

namespace galvaplan::control {

void ControlContext::Validate() const {
  if (scenario == nullptr) throw std::invalid_argument("ControlContext: scenario is null");
  auto positive = [](const char* name, double v) {
    if (!std::isfinite(v) || v <= 0.0) {
      throw std::invalid_argument(std::string("ControlContext: ") + name +
                                  " must be finite and > 0, got " + std::to_string(v));
    }
  };
  auto non_negative = [](const char* name, double v) {
    if (!std::isfinite(v) || v < 0.0) {
      throw std::invalid_argument(std::string("ControlContext: ") + name +
                                  " must be finite and >= 0, got " + std::to_string(v));
    }
  };
  positive("tick_period", tick_period);
  positive("camera_period", camera_period);
  non_negative("camera_latency", camera_latency);
  non_negative("position_noise", position_noise);
  non_negative("angle_noise", angle_noise);
  non_negative("response_lag", response_lag);
  if (sway) sway->Validate();
  if (initial_field && !initial_field->allFinite()) {
    throw std::invalid_argument("ControlContext: initial_field must be finite");
  }
}

OpenLoopController::OpenLoopController(model::FieldSchedule schedule)
    : schedule_(std::move(schedule)) {
  if (schedule_.empty()) throw std::invalid_argument("OpenLoopController: empty schedule");
}

void OpenLoopController::Reset(const ControlContext& context) {
  context.Validate();
  hint_ = 0;
  finished_ = false;
}

FieldVector OpenLoopController::Update(const Measurement& m) noexcept {
  finished_ = m.time >= schedule_.Duration();
  return schedule_.FieldAt(m.time, &hint_);
}

void PointAtWaypointController::Options::Validate() const {
  if (!std::isfinite(aim_fraction) || aim_fraction <= 0.0 || aim_fraction > 1.0) {
    throw std::invalid_argument("PointAtWaypointController: aim_fraction must be in (0, 1], got " +
                                std::to_string(aim_fraction));
  }
}

PointAtWaypointController::PointAtWaypointController(const Options& options) : options_(options) {
  options_.Validate();
}

void PointAtWaypointController::Reset(const ControlContext& context) {
  context.Validate();
  scenario_ = context.scenario;
  const auto& bounds = scenario_->field;
  max_step_ = bounds.max_rate ? *bounds.max_rate * context.tick_period
                              : std::numeric_limits<double>::infinity();
  aim_ = options_.aim_fraction * bounds.max_magnitude;
  next_ = 0;
  // A free start aims from the scenario's start at once; else the field slews from the given one.
  field_ = context.initial_field.value_or(FieldVector::Zero());
  if (!context.initial_field && !scenario_->waypoints.empty()) {
    const Eigen::Vector2d to =
        scenario_->waypoints[0].position - Eigen::Vector2d(scenario_->start.x, scenario_->start.y);
    if (to.norm() > 0.0) field_ = aim_ * to.normalized();
  }
}

bool PointAtWaypointController::Finished() const noexcept {
  return scenario_ != nullptr && next_ >= scenario_->waypoints.size();
}

FieldVector PointAtWaypointController::Update(const Measurement& m) noexcept {
  if (scenario_ == nullptr || !m.valid) return field_;
  const auto& waypoints = scenario_->waypoints;
  while (next_ < waypoints.size() &&
         (waypoints[next_].position - m.position).norm() <= waypoints[next_].radius) {
    ++next_;
  }
  if (next_ >= waypoints.size()) return field_;
  const Eigen::Vector2d to = waypoints[next_].position - m.position;
  const double distance = to.norm();
  if (!(distance > 0.0)) return field_;
  FieldVector step = aim_ * to / distance - field_;
  const double n = step.norm();
  if (n > max_step_) step *= max_step_ / n;
  field_ += step;
  return field_;
}

}  // namespace galvaplan::control
