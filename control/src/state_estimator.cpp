#include "galvaplan/control/state_estimator.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "galvaplan/model/field.hpp"
#include "galvaplan/model/sway.hpp"

namespace galvaplan::control {

model::CellParameters EstimatedCell(const model::CellParameters& nominal, double speed_scale,
                                    double torque_scale) noexcept {
  const auto clamp = [](double k) { return std::isfinite(k) ? std::clamp(k, 0.5, 2.0) : 1.0; };
  const double kv = clamp(speed_scale), kt = clamp(torque_scale);
  model::CellParameters cell = nominal;
  cell.f0n *= kv;
  cell.delta *= kv / kt;
  return cell;
}

namespace {

constexpr double kPi = std::numbers::pi;

bool PositiveFinite(double v) {
  return std::isfinite(v) && v > 0.0;
}

long TickOf(double t, double period) {
  return std::lround(t / period);
}

}  // namespace

void StateEstimator::Options::Validate() const {
  auto fail = [](const std::string& what) {
    throw std::invalid_argument("state estimator: " + what);
  };
  if (phase_hypotheses < 1 || phase_hypotheses > 64) fail("phase_hypotheses must be in [1, 64]");
  if (!PositiveFinite(position_process)) fail("position_process must be > 0");
  if (!PositiveFinite(angle_process)) fail("angle_process must be > 0");
  if (!PositiveFinite(phase_process)) fail("phase_process must be > 0");
  if (!PositiveFinite(scale_process)) fail("scale_process must be > 0");
  if (!(std::isfinite(speed_scale_sigma) && speed_scale_sigma >= 0.0 && speed_scale_sigma < 1.0)) {
    fail("speed_scale_sigma must be in [0, 1)");
  }
  if (!(std::isfinite(torque_scale_sigma) && torque_scale_sigma >= 0.0 &&
        torque_scale_sigma < 1.0)) {
    fail("torque_scale_sigma must be in [0, 1)");
  }
  if (!std::isfinite(start_heading_sigma)) fail("start_heading_sigma must be finite");
}

void StateEstimator::Reset(const ControlContext& context, const Options& options) {
  context.Validate();
  options.Validate();
  options_ = options;
  scenario_ = context.scenario;
  dynamics_.emplace(scenario_->cell);
  sway_ = context.sway.has_value();
  if (sway_) {
    const model::SwayParameters& p = *context.sway;
    omega_ = p.angular_velocity / p.amplitude_x;
    slope_ = p.angular_velocity * p.amplitude_y / p.amplitude_x;
  } else {
    omega_ = slope_ = 0.0;
  }
  period_ = context.tick_period;
  lag_ = context.response_lag;
  const double ps = std::max(context.position_noise, 1e-7);
  const double as = std::max(context.angle_noise, 1e-3);
  measurement_variance_ = {ps * ps, ps * ps, as * as};
  bank_.assign(static_cast<std::size_t>(sway_ ? options.phase_hypotheses : 1), Filter{});
  // The buffer spans the latency and three camera periods (a frame may be late or lost).
  const auto span = static_cast<std::size_t>(
      std::ceil((context.camera_latency + 3.0 * context.camera_period) / period_) + 8.0);
  applied_.assign(span, FieldVector::Zero());
  // A frame that arrives at tick a was taken at tick a − L, L = ⌈latency / Δ⌉ (frames are taken
  // on ticks and delivered at the first tick at or after their time + latency): at tick n every
  // frame still to come was taken at n + 1 − L or later, and the fields are known up to n − 1.
  const long latency_ticks =
      std::max(1L, static_cast<long>(std::ceil(context.camera_latency / period_ - 1e-9)));
  ahead_margin_ = latency_ticks - 1;
  applied_count_ = 0;
  before_start_ = context.initial_field.value_or(FieldVector::Zero());
  bank_tick_ = 0;
  bank_acting_ = before_start_;
  started_ = false;
  last_frame_time_ = -1.0;
  best_ = 0;
  now_mean_.setZero();
  now_acting_ = before_start_;
  now_tick_ = 0;
  estimate_ = StateEstimate{};
  estimate_.acting_field = before_start_;
}

StateEstimator::State StateEstimator::Derivative(const State& s, const FieldVector& acting,
                                                 double t, Covariance* jacobian) const {
  const model::OverdampedDynamics::State x(s[kX], s[kY], s[kBody]);
  model::OverdampedDynamics::State d;
  model::OverdampedDynamics::StateJacobian dfdx;
  dynamics_->Linearize(x, acting, &d, jacobian ? &dfdx : nullptr, nullptr);
  const double kv = s[kSpeedScale], kt = s[kTorqueScale];
  State f = State::Zero();
  f[kX] = kv * d[0];
  f[kY] = kv * d[1];
  f[kBody] = kt * d[2];
  double dsway = 0.0;
  if (sway_) {
    const double u = omega_ * t + s[kPhase];
    const double su = std::sin(u), cu = std::cos(u);
    const double q = 1.0 + slope_ * slope_ * su * su;
    f[kBody] += -slope_ * omega_ * cu / q;
    dsway = slope_ * omega_ * su * (q + 2.0 * slope_ * slope_ * cu * cu) / (q * q);
  }
  if (jacobian) {
    Covariance& j = *jacobian;
    j.setZero();
    j(kX, kBody) = kv * dfdx(0, 2);
    j(kY, kBody) = kv * dfdx(1, 2);
    j(kBody, kBody) = kt * dfdx(2, 2);
    j(kBody, kPhase) = dsway;
    j(kX, kSpeedScale) = d[0];
    j(kY, kSpeedScale) = d[1];
    j(kBody, kTorqueScale) = d[2];
  }
  return f;
}

FieldVector StateEstimator::FieldAtTick(long tick) const {
  if (tick < 0 || applied_count_ == 0) return before_start_;
  const long last = applied_count_ - 1;
  const long k = std::min(tick, last);  // beyond the record: the last field holds
  return applied_[static_cast<std::size_t>(k) % applied_.size()];
}

// One tick of the mean (midpoint rule); `acting` advances through the lag.
void StateEstimator::StepMean(State& s, FieldVector& acting, long tick) const {
  const double h = period_, t = static_cast<double>(tick) * h;
  const FieldVector applied = FieldAtTick(tick);
  FieldVector mid = applied, end = applied;
  if (lag_ > 0.0) {
    mid = applied + (acting - applied) * std::exp(-0.5 * h / lag_);
    end = applied + (acting - applied) * std::exp(-h / lag_);
  }
  const State k1 = Derivative(s, lag_ > 0.0 ? acting : applied, t, nullptr);
  const State k2 = Derivative(s + 0.5 * h * k1, mid, t + 0.5 * h, nullptr);
  s += h * k2;
  acting = end;
}

void StateEstimator::StepFilter(Filter& f, FieldVector& acting, long tick) const {
  const double h = period_, t = static_cast<double>(tick) * h;
  Covariance j;
  const FieldVector applied = FieldAtTick(tick);
  const FieldVector at =
      lag_ > 0.0 ? FieldVector(applied + (acting - applied) * std::exp(-0.5 * h / lag_)) : applied;
  // The Jacobian at the start, the mean by the midpoint rule.
  (void)Derivative(f.mean, at, t + 0.5 * h, &j);
  FieldVector a = acting;
  StepMean(f.mean, a, tick);
  const Covariance A = Covariance::Identity() + h * j;
  f.covariance = A * f.covariance * A.transpose();
  f.covariance(kX, kX) += options_.position_process * h;
  f.covariance(kY, kY) += options_.position_process * h;
  f.covariance(kBody, kBody) += options_.angle_process * h;
  if (sway_) f.covariance(kPhase, kPhase) += options_.phase_process * h;
  f.covariance(kSpeedScale, kSpeedScale) += options_.scale_process * h;
  f.covariance(kTorqueScale, kTorqueScale) += options_.scale_process * h;
}

void StateEstimator::AdvanceBank(long to_tick) {
  for (long k = bank_tick_; k < to_tick; ++k) {
    FieldVector acting = bank_acting_;
    for (Filter& f : bank_) {
      acting = bank_acting_;
      StepFilter(f, acting, k);
    }
    bank_acting_ = acting;
  }
  bank_tick_ = std::max(bank_tick_, to_tick);
}

void StateEstimator::StartBank(const Measurement& m) {
  const double t = m.frame_time;
  const auto n = static_cast<double>(bank_.size());
  const double sp = std::sqrt(measurement_variance_[0]), sa = std::sqrt(measurement_variance_[2]);
  const bool prior = options_.start_heading_sigma > 0.0 && t <= 0.05;
  for (std::size_t i = 0; i < bank_.size(); ++i) {
    Filter& f = bank_[i];
    f.mean.setZero();
    f.mean[kX] = m.position.x();
    f.mean[kY] = m.position.y();
    f.mean[kBody] = m.body_angle;
    f.mean[kPhase] = sway_ ? model::WrapAngle(2.0 * kPi * static_cast<double>(i) / n) : 0.0;
    f.mean[kSpeedScale] = 1.0;
    f.mean[kTorqueScale] = 1.0;
    f.covariance.setZero();
    f.covariance(kX, kX) = f.covariance(kY, kY) = sp * sp;
    f.covariance(kBody, kBody) = sa * sa;
    f.covariance(kPhase, kPhase) = sway_ ? (kPi / n) * (kPi / n) : 1e-12;
    f.covariance(kSpeedScale, kSpeedScale) =
        std::max(options_.speed_scale_sigma * options_.speed_scale_sigma, 1e-12);
    f.covariance(kTorqueScale, kTorqueScale) =
        std::max(options_.torque_scale_sigma * options_.torque_scale_sigma, 1e-12);
    f.log_likelihood = 0.0;
    if (prior && sway_) {
      const double u = omega_ * t + f.mean[kPhase];
      const double mean_axis = m.body_angle - std::atan(-slope_ * std::sin(u));
      const double e = model::WrapAngle(mean_axis - scenario_->start.heading);
      const double s = options_.start_heading_sigma;
      f.log_likelihood = -0.5 * e * e / (s * s);
    }
  }
  bank_tick_ = TickOf(t, period_);
  bank_acting_ = FieldAtTick(bank_tick_ - 1);
  if (lag_ <= 0.0) bank_acting_ = FieldAtTick(bank_tick_);
  started_ = true;
}

void StateEstimator::Correct(const Measurement& m) {
  double best = -1e300;
  for (Filter& f : bank_) {
    const Eigen::Vector3d nu(m.position.x() - f.mean[kX], m.position.y() - f.mean[kY],
                             model::WrapAngle(m.body_angle - f.mean[kBody]));
    const Eigen::Matrix3d S =
        f.covariance.topLeftCorner<3, 3>() + Eigen::Matrix3d(measurement_variance_.asDiagonal());
    const Eigen::Matrix3d S_inv = S.inverse();
    const Eigen::Matrix<double, kStateSize, 3> K = f.covariance.leftCols<3>() * S_inv;
    f.mean += K * nu;
    if (sway_) f.mean[kPhase] = model::WrapAngle(f.mean[kPhase]);
    // Joseph form: (I − K H) P (I − K H)ᵀ + K R Kᵀ.
    Covariance IKH = Covariance::Identity();
    IKH.leftCols<3>() -= K;
    f.covariance = IKH * f.covariance * IKH.transpose() +
                   K * measurement_variance_.asDiagonal() * K.transpose();
    f.log_likelihood += -0.5 * (nu.dot(S_inv * nu) + std::log(S.determinant()));
    best = std::max(best, f.log_likelihood);
  }
  // Keep the log-likelihoods bounded: only their differences matter.
  for (Filter& f : bank_)
    f.log_likelihood = std::max(f.log_likelihood - best, -1e6);
}

void StateEstimator::Publish(long now_tick) {
  const State& s = now_mean_;
  const double t = static_cast<double>(now_tick) * period_;
  estimate_.time = t;
  estimate_.valid = true;
  estimate_.position = {s[kX], s[kY]};
  estimate_.body_angle = s[kBody];
  estimate_.sway_phase = s[kPhase];
  estimate_.speed_scale = s[kSpeedScale];
  estimate_.torque_scale = s[kTorqueScale];
  estimate_.torque_scale_sigma =
      std::sqrt(std::max(bank_[best_].covariance(kTorqueScale, kTorqueScale), 0.0));
  estimate_.acting_field = now_acting_;
  if (sway_) {
    const double u = omega_ * t + s[kPhase];
    const double su = std::sin(u);
    estimate_.sway_angle = std::atan(-slope_ * su);
    estimate_.sway_rate = -slope_ * omega_ * std::cos(u) / (1.0 + slope_ * slope_ * su * su);
    estimate_.sway_acceleration = model::SpiralAccelerationAt(slope_, omega_, u);
    double total = 0.0;
    for (const Filter& f : bank_)
      total += std::exp(f.log_likelihood);
    estimate_.phase_confidence = total > 0.0 ? std::exp(bank_[best_].log_likelihood) / total : 0.0;
  } else {
    estimate_.sway_angle = estimate_.sway_rate = estimate_.sway_acceleration = 0.0;
    estimate_.phase_confidence = 1.0;
  }
  estimate_.mean_axis = s[kBody] - estimate_.sway_angle;
}

const StateEstimate& StateEstimator::Update(const Measurement& m) noexcept {
  const long now = TickOf(m.time, period_);
  const long span = static_cast<long>(applied_.size()) - 2;
  bool rebuilt = false;
  if (m.valid && m.frame_time > last_frame_time_ && std::isfinite(m.position.x()) &&
      std::isfinite(m.position.y()) && std::isfinite(m.body_angle)) {
    const long frame_tick = std::min(TickOf(m.frame_time, period_), now);
    if (now - frame_tick <= span) {
      if (!started_) {
        StartBank(m);
      } else if (frame_tick >= bank_tick_) {
        AdvanceBank(frame_tick);
        Correct(m);
      }
      last_frame_time_ = m.frame_time;
      rebuilt = true;
    }
  }
  if (!started_) {
    estimate_.time = m.time;
    estimate_.valid = false;
    return estimate_;
  }
  if (now - bank_tick_ > span) {  // no frame for the buffer's span: dead reckoning
    AdvanceBank(now - span);
    rebuilt = true;
  } else if (options_.step_between_frames && !rebuilt && bank_tick_ < now - ahead_margin_) {
    // Between frames the bank moves one tick toward the oldest moment a frame still to come
    // can have been taken: the same steps with the same fields it would take when that frame
    // arrives, done one per tick instead of all at once, so the frame's tick is left only the
    // correction. The estimate is unchanged (the prediction to now is the best filter's mean,
    // stepped alike).
    AdvanceBank(bank_tick_ + 1);
  }
  if (rebuilt) {
    best_ = 0;
    for (std::size_t i = 1; i < bank_.size(); ++i)
      if (bank_[i].log_likelihood > bank_[best_].log_likelihood) best_ = i;
    now_mean_ = bank_[best_].mean;
    now_acting_ = bank_acting_;
    now_tick_ = bank_tick_;
  }
  for (; now_tick_ < now; ++now_tick_)
    StepMean(now_mean_, now_acting_, now_tick_);
  Publish(now);
  return estimate_;
}

void StateEstimator::Applied(const FieldVector& field) noexcept {
  applied_[static_cast<std::size_t>(applied_count_) % applied_.size()] = field;
  ++applied_count_;
}

}  // namespace galvaplan::control
