// ETDRK4 for the full model; the maths is at the top of integrators.hpp.
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "etdrk4.hpp"
#include "galvaplan/model/integrators.hpp"
#include "simulation_driver.hpp"

namespace galvaplan::model {
namespace {

template <typename Axis>
class EtdStepper {
 public:
  using State = FullDynamics::State;
  static constexpr bool kAdaptive = false;

  EtdStepper(const FullDynamics& dyn, const FieldSchedule& schedule, double max_step, Axis axis)
      : dyn_(dyn), core_(dyn), schedule_(schedule), max_step_(max_step), axis_(axis) {}

  double max_step() const { return max_step_; }
  double initial_step() const { return max_step_; }

  void Advance(double t, const State& y, double h, State& out) {
    core_.Advance(
        t, y, h,
        [this](double ts, double heading, bool left_limit) {
          return Forcing(ts, heading, left_limit);
        },
        out);
  }

 private:
  // The forcing at time t under the schedule, at the axis angle.
  Eigen::Vector3d Forcing(double t, double heading, bool left_limit) {
    // Re-stepping from the same start (event location) asks for the same first stage again.
    if (t == last_t_ && heading == last_heading_ && left_limit == last_left_) return last_forcing_;
    last_t_ = t;
    last_heading_ = heading;
    last_left_ = left_limit;
    const FieldVector e =
        left_limit ? schedule_.LeftLimitAt(t, &hint_) : schedule_.FieldAt(t, &hint_);
    last_forcing_ = dyn_.Forcing(axis_(t, heading), e);
    return last_forcing_;
  }

  const FullDynamics& dyn_;
  detail::Etdrk4 core_;
  const FieldSchedule& schedule_;
  double max_step_;
  Axis axis_;
  std::size_t hint_ = 0;
  double last_t_ = std::numeric_limits<double>::quiet_NaN();
  double last_heading_ = 0.0;
  bool last_left_ = false;
  Eigen::Vector3d last_forcing_ = Eigen::Vector3d::Zero();
};

}  // namespace

void ExponentialIntegrator::Options::Validate() const {
  if (!std::isfinite(max_step) || max_step <= 0.0 || max_step > 1.0) {
    throw std::invalid_argument("ExponentialIntegrator max_step must be in (0, 1] s, got " +
                                std::to_string(max_step));
  }
}

ExponentialIntegrator::ExponentialIntegrator(const FullDynamics& dynamics, const Options& options)
    : dynamics_(dynamics), options_(options) {
  options_.Validate();
}

SimulationResult<FullDynamics::State> ExponentialIntegrator::Simulate(
    const FullDynamics::State& initial, const FieldSchedule& schedule,
    const SimulationOptions& options, const SwayPath* sway) const {
  if (!initial.allFinite()) throw std::invalid_argument("initial state must be finite");
  if (sway) {
    EtdStepper<detail::WithSway> stepper(dynamics_, schedule, options_.max_step,
                                         detail::WithSway{sway});
    return detail::SimulationDriver(stepper, schedule, options).Run(initial);
  }
  EtdStepper<detail::NoSway> stepper(dynamics_, schedule, options_.max_step, detail::NoSway{});
  return detail::SimulationDriver(stepper, schedule, options).Run(initial);
}

}  // namespace galvaplan::model
