// Dormand–Prince 5(4) with error control for the overdamped model (integrators.hpp).
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "galvaplan/model/integrators.hpp"
#include "simulation_driver.hpp"

namespace galvaplan::model {
namespace {

// Dormand & Prince (1980) coefficients.
constexpr double c2 = 1.0 / 5, c3 = 3.0 / 10, c4 = 4.0 / 5, c5 = 8.0 / 9;
constexpr double a21 = 1.0 / 5;
constexpr double a31 = 3.0 / 40, a32 = 9.0 / 40;
constexpr double a41 = 44.0 / 45, a42 = -56.0 / 15, a43 = 32.0 / 9;
constexpr double a51 = 19372.0 / 6561, a52 = -25360.0 / 2187, a53 = 64448.0 / 6561,
                 a54 = -212.0 / 729;
constexpr double a61 = 9017.0 / 3168, a62 = -355.0 / 33, a63 = 46732.0 / 5247, a64 = 49.0 / 176,
                 a65 = -5103.0 / 18656;
constexpr double b1 = 35.0 / 384, b3 = 500.0 / 1113, b4 = 125.0 / 192, b5 = -2187.0 / 6784,
                 b6 = 11.0 / 84;
// b − b̂ (fifth minus fourth order weights).
constexpr double e1 = 71.0 / 57600, e3 = -71.0 / 16695, e4 = 71.0 / 1920, e5 = -17253.0 / 339200,
                 e6 = 22.0 / 525, e7 = -1.0 / 40;

using State = OverdampedDynamics::State;

// The seven Dormand–Prince stages from k1 = f(0, y): f(c, x) is the right-hand side at the
// fraction c of the step. Writes the fifth-order solution and the error estimate; returns k7.
template <typename RightHandSide>
State DormandPrinceStages(RightHandSide&& f, const State& y, const State& k1, double h, State& out,
                          State& err) {
  const State k2 = f(c2, y + h * (a21 * k1));
  const State k3 = f(c3, y + h * (a31 * k1 + a32 * k2));
  const State k4 = f(c4, y + h * (a41 * k1 + a42 * k2 + a43 * k3));
  const State k5 = f(c5, y + h * (a51 * k1 + a52 * k2 + a53 * k3 + a54 * k4));
  const State k6 = f(1.0, y + h * (a61 * k1 + a62 * k2 + a63 * k3 + a64 * k4 + a65 * k5));
  out = y + h * (b1 * k1 + b3 * k3 + b4 * k4 + b5 * k5 + b6 * k6);
  const State k7 = f(1.0, out);
  err = h * (e1 * k1 + e3 * k3 + e4 * k4 + e5 * k5 + e6 * k6 + e7 * k7);
  return k7;
}

template <typename Axis>
class DopriStepper {
 public:
  using State = OverdampedDynamics::State;
  static constexpr bool kAdaptive = true;

  DopriStepper(const OverdampedDynamics& dyn, const FieldSchedule& schedule,
               const AdaptiveIntegrator::Options& opt, Axis axis)
      : dyn_(dyn), schedule_(schedule), opt_(opt), axis_(axis) {}

  double max_step() const { return opt_.max_step; }
  double initial_step() const { return std::min(opt_.initial_step, opt_.max_step); }
  long max_steps() const { return opt_.max_steps; }

  void Advance(double t, const State& y, double h, State& out) {
    State err;
    Stages(t, y, h, out, err);
  }

  bool TryStep(double t, const State& y, double h, State& out, double& h_next) {
    State err;
    const State k7 = Stages(t, y, h, out, err);
    double norm = 0.0;
    const double atol[3] = {opt_.position_tolerance, opt_.position_tolerance,
                            opt_.heading_tolerance};
    for (int i = 0; i < 3; ++i) {
      const double scale =
          atol[i] + opt_.relative_tolerance * std::max(std::abs(y[i]), std::abs(out[i]));
      norm = std::max(norm, std::abs(err[i]) / scale);
    }
    if (!std::isfinite(norm)) {
      h_next = 0.2 * h;
      return false;
    }
    const double factor = norm == 0.0 ? 5.0 : std::clamp(0.9 * std::pow(norm, -0.2), 0.2, 5.0);
    if (norm <= 1.0) {
      h_next = h * factor;
      // First same as last: k7 is f at the new point.
      fsal_valid_ = true;
      fsal_t_ = t + h;
      fsal_y_ = out;
      fsal_k_ = k7;
      fsal_e_ = last_end_field_;
      return true;
    }
    h_next = h * std::min(1.0, factor);
    return false;
  }

 private:
  State F(double t, const State& y, const FieldVector& e) {
    return dyn_.Rates(axis_(t, y[OverdampedDynamics::kHeading]), e);
  }
  State F(double t, const State& y) { return F(t, y, schedule_.FieldAt(t, &hint_)); }

  // The seven stages; returns k7 = f(t + h, out), writes the solution and the error estimate.
  State Stages(double t, const State& y, double h, State& out, State& err) {
    // k1 from the previous step's k7 unless the step starts on a jump (k7 saw the left limit).
    const FieldVector e_start = schedule_.FieldAt(t, &hint_);
    const State k1 = (fsal_valid_ && fsal_t_ == t && fsal_y_ == y && fsal_e_ == e_start)
                         ? fsal_k_
                         : F(t, y, e_start);
    // The stages at t + h use the field's left limit: a step landing on a jump ends before it.
    const FieldVector e_end = schedule_.LeftLimitAt(t + h, &hint_);
    last_end_field_ = e_end;
    return DormandPrinceStages(
        [&](double c, const State& x) { return c == 1.0 ? F(t + h, x, e_end) : F(t + c * h, x); },
        y, k1, h, out, err);
  }

  const OverdampedDynamics& dyn_;
  const FieldSchedule& schedule_;
  const AdaptiveIntegrator::Options& opt_;
  Axis axis_;
  std::size_t hint_ = 0;
  bool fsal_valid_ = false;
  double fsal_t_ = 0.0;
  State fsal_y_ = State::Zero(), fsal_k_ = State::Zero();
  FieldVector fsal_e_ = FieldVector::Zero(), last_end_field_ = FieldVector::Zero();
};

}  // namespace

void AdaptiveIntegrator::Options::Validate() const {
  auto positive = [](const char* name, double v) {
    if (!std::isfinite(v) || v <= 0.0) {
      throw std::invalid_argument(std::string("AdaptiveIntegrator ") + name +
                                  " must be finite and > 0, got " + std::to_string(v));
    }
  };
  positive("relative_tolerance", relative_tolerance);
  positive("position_tolerance", position_tolerance);
  positive("heading_tolerance", heading_tolerance);
  positive("initial_step", initial_step);
  positive("max_step", max_step);
  if (max_steps <= 0) throw std::invalid_argument("AdaptiveIntegrator max_steps must be > 0");
}

AdaptiveIntegrator::AdaptiveIntegrator(const OverdampedDynamics& dynamics, const Options& options)
    : dynamics_(dynamics), options_(options) {
  options_.Validate();
}

SimulationResult<OverdampedDynamics::State> AdaptiveIntegrator::Simulate(
    const OverdampedDynamics::State& initial, const FieldSchedule& schedule,
    const SimulationOptions& options, const SwayPath* sway) const {
  if (!initial.allFinite()) throw std::invalid_argument("initial state must be finite");
  if (sway) {
    DopriStepper<detail::WithSway> stepper(dynamics_, schedule, options_, detail::WithSway{sway});
    return detail::SimulationDriver(stepper, schedule, options).Run(initial);
  }
  DopriStepper<detail::NoSway> stepper(dynamics_, schedule, options_, detail::NoSway{});
  return detail::SimulationDriver(stepper, schedule, options).Run(initial);
}

OverdampedStepper::OverdampedStepper(const OverdampedDynamics& dynamics) : dynamics_(dynamics) {}

OverdampedDynamics::State OverdampedStepper::Step(const OverdampedDynamics::State& x,
                                                  const FieldVector& field_begin,
                                                  const FieldVector& field_end, double h) const {
  const auto rates = [&](double c, const State& y) {
    return dynamics_.Rates(y[OverdampedDynamics::kHeading],
                           field_begin + c * (field_end - field_begin));
  };
  State out, err;
  DormandPrinceStages(rates, x, rates(0.0, x), h, out, err);
  return out;
}

}  // namespace galvaplan::model
