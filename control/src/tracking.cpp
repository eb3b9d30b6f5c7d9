#include "galvaplan/control/tracking.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

#include "galvaplan/model/dynamics.hpp"
#include "galvaplan/model/field.hpp"
#include "galvaplan/model/integrators.hpp"
#include "galvaplan/model/verification.hpp"

namespace galvaplan::control {
namespace {

bool PositiveFinite(double v) {
  return std::isfinite(v) && v > 0.0;
}

// The first search after a new reference looks this far ahead [s]: the cell has moved on by
// the re-plan's latency since the reference's start.
constexpr double kSwapSearch = 1.0;

}  // namespace

void TrackingReserve::Validate() const {
  auto fraction = [](const char* name, double v, double hi) {
    if (!(std::isfinite(v) && v >= 0.0 && v < hi)) {
      throw std::invalid_argument(std::string("tracking reserve: ") + name + " must be in [0, " +
                                  std::to_string(hi) + ")");
    }
  };
  if (!(std::isfinite(waypoint_fraction) && waypoint_fraction > 0.0 && waypoint_fraction <= 1.0)) {
    throw std::invalid_argument("tracking reserve: waypoint_fraction must be in (0, 1]");
  }
  if (!(std::isfinite(clearance) && clearance >= 0.0 && clearance <= 1e-3)) {
    throw std::invalid_argument("tracking reserve: clearance must be in [0, 1e-3] m");
  }
  fraction("turn_reserve", turn_reserve, 0.9);
  fraction("rate_reserve", rate_reserve, 0.9);
  fraction("min_field_fraction", min_field_fraction, 1.0);
  fraction("turn_rate_reserve", turn_rate_reserve, 0.9);
}

std::array<TrackingReserve, 3> RelaxedReserves(const TrackingReserve& full) {
  TrackingReserve half = full;
  half.waypoint_fraction = 0.75;
  half.clearance *= 0.5;
  half.turn_reserve *= 0.5;
  half.rate_reserve *= 0.5;
  half.min_field_fraction *= 0.5;
  half.turn_rate_reserve *= 0.5;
  const TrackingReserve none{1.0, 0.0, 0.0, 0.0, 0.0, 0.0};
  return {full, half, none};
}

RelaxedPlan PlanWithRelaxedReserves(const model::Scenario& scenario, const TrackingReserve& full,
                                    const ReservePlanner& plan) {
  RelaxedPlan out;
  for (const TrackingReserve& r : RelaxedReserves(full)) {
    out.schedule = plan(TrackingScenario(scenario, r), out.message);
    if (out.schedule) {
      out.reserve = r;
      return out;
    }
    out.relaxed = true;
  }
  return out;
}

model::Scenario TrackingScenario(const model::Scenario& scenario, const TrackingReserve& reserve) {
  reserve.Validate();
  model::Scenario s = scenario;
  for (model::Waypoint& w : s.waypoints) {
    w.radius *= reserve.waypoint_fraction;
    w.heading_tolerance *= reserve.waypoint_fraction;
  }
  for (model::Obstacle& o : s.obstacles)
    o.radius += reserve.clearance;
  if (s.chamber) {
    s.chamber->x_min += reserve.clearance;
    s.chamber->x_max -= reserve.clearance;
    s.chamber->y_min += reserve.clearance;
    s.chamber->y_max -= reserve.clearance;
  }
  s.cell.delta /= 1.0 - reserve.turn_reserve;
  s.turn_rate_fraction = std::min(s.turn_rate_fraction, 1.0 - reserve.turn_rate_reserve);
  if (s.field.max_rate) *s.field.max_rate *= 1.0 - reserve.rate_reserve;
  s.field.min_magnitude =
      std::max(s.field.min_magnitude, reserve.min_field_fraction * s.field.max_magnitude);
  s.Validate();
  return s;
}

bool StartNearerThanTurnRound(const model::Scenario& s) {
  if (!s.field.max_rate || !(*s.field.max_rate > 0.0)) return false;
  const double turn_round = 2.0 * s.field.max_magnitude / *s.field.max_rate;
  const double speed = model::OverdampedDynamics(s.cell)
                           .Rates(0.0, model::FieldVector(s.field.max_magnitude, 0.0))
                           .head<2>()
                           .norm();
  const Eigen::Vector2d p(s.start.x, s.start.y);
  double nearest = std::numeric_limits<double>::infinity();
  if (s.chamber) {
    const model::Chamber& c = *s.chamber;
    nearest = std::min({p.x() - c.x_min, c.x_max - p.x(), p.y() - c.y_min, c.y_max - p.y()});
  }
  for (const model::Obstacle& o : s.obstacles)
    nearest = std::min(nearest, (p - o.centre).norm() - o.radius);
  return nearest < speed * turn_round;
}

bool FieldTurnsAStartAwayFromRoute(double heading, double sway_extreme, double chord,
                                   const Eigen::Vector2d& first_field) noexcept {
  if (!(first_field.squaredNorm() > 0.0)) return false;
  const double psi = std::atan2(first_field.y(), first_field.x());
  for (const double b : {heading - sway_extreme, heading + sway_extreme}) {
    const double need = model::WrapAngle(chord - b);         // the turn toward the route
    if (std::abs(need) >= 0.5 * std::numbers::pi) continue;  // either way round will do
    if (need * std::sin(psi - b) < 0.0) return true;
  }
  return false;
}

double SwayExtremeAngle(const model::SwayParameters& sway) noexcept {
  if (!sway.spiral || !(sway.amplitude_x > 0.0)) return 0.0;
  return std::atan(sway.angular_velocity * sway.amplitude_y / sway.amplitude_x);
}

bool ObstacleInTheWay(const model::Scenario& scenario, const Eigen::Vector2d& from,
                      const Eigen::Vector2d& to) noexcept {
  for (const model::Obstacle& o : scenario.obstacles) {
    if (model::SegmentDistance(from, to, o.centre) < o.radius) return true;
  }
  return false;
}

void ReferencePath::Build(const model::CellParameters& cell, const model::Pose& start,
                          const model::FieldSchedule& schedule, double step, double extension,
                          const Weights& weights, const model::SwayPath* sway, double lag,
                          const model::FieldVector& start_acting, double feedback_lag) {
  if (schedule.empty()) throw std::invalid_argument("reference path: the schedule is empty");
  if (!(std::isfinite(lag) && lag >= 0.0) || !start_acting.allFinite()) {
    throw std::invalid_argument("reference path: the lag must be >= 0, its start field finite");
  }
  if (!(std::isfinite(feedback_lag) && feedback_lag >= 0.0)) {
    throw std::invalid_argument("reference path: the feedback lag must be >= 0");
  }
  if (!PositiveFinite(step)) throw std::invalid_argument("reference path: step must be > 0");
  if (!(std::isfinite(extension) && extension >= 0.0)) {
    throw std::invalid_argument("reference path: extension must be >= 0");
  }
  if (!PositiveFinite(weights.cross_track) || !PositiveFinite(weights.heading) ||
      !PositiveFinite(weights.turn_rate)) {
    throw std::invalid_argument("reference path: weights must be > 0");
  }
  const model::OverdampedDynamics dynamics(cell);
  step_ = step;
  duration_ = schedule.Duration();
  const auto n = static_cast<std::size_t>(std::ceil(duration_ / step)) + 2;
  const auto n_ext = static_cast<std::size_t>(std::ceil(extension / step));
  samples_.clear();
  samples_.reserve(n + n_ext);
  std::fill(arrivals_.begin(), arrivals_.end(), std::numeric_limits<double>::quiet_NaN());
  std::fill(arrival_samples_.begin(), arrival_samples_.end(), kNoSample);
  // The nominal path by the model's own integrator (adaptive Dormand–Prince on the overdamped
  // model, integrators.hpp), sampled every `step` up to the plan's end.
  // Through a lag the cell acts on the schedule's field as the lag lets it: the path and the
  // samples' magnitudes are those of the acting field (at the plant's 1 ms, or the step).
  const std::optional<model::FieldSchedule> acting =
      lag > 0.0 ? std::optional<model::FieldSchedule>(model::ActingFieldSchedule(
                      schedule, lag, start_acting, std::min(step, 1e-3), duration_))
                : std::nullopt;
  const model::FieldSchedule& played = acting ? *acting : schedule;
  std::size_t hint = 0;
  const auto field = [&](double t) { return played.FieldAt(std::min(t, duration_), &hint); };
  // With the plan's sway, the body axis b = φ + φ̄(t) is what the cilia act at (Sec. 3.5):
  // the sample's heading is b, its turn rate ḃ = τ/D' + φ̄'(t).
  const auto sample = [&](double t, const model::OverdampedDynamics::State& x) {
    const model::FieldVector e = field(t);
    const double swayed = sway ? sway->SpiralAngle(t) : 0.0;
    const double sway_rate = sway ? sway->SpiralRate(t) : 0.0;
    const auto d = dynamics.Rates(x[2] + swayed, e);
    const double b = x[2] + swayed, m = e.norm();
    const double along = m > 0.0 ? (e.x() * std::cos(b) + e.y() * std::sin(b)) / m : 1.0;
    samples_.push_back({t, x[0], x[1], b, d[2] + sway_rate, std::hypot(d[0], d[1]), m, 0.0, 0.0,
                        sway_rate, 0.0, along});
  };
  double mean_axis = start.heading;  // φ at the plan's end
  const model::OverdampedDynamics::State x0(start.x, start.y, start.heading);
  if (duration_ > 0.0) {
    model::SimulationOptions so;
    so.duration = duration_;
    so.output_interval = step;
    const auto run = model::AdaptiveIntegrator(dynamics).Simulate(x0, played, so, sway);
    for (std::size_t i = 0; i < run.times.size(); ++i)
      sample(run.times[i], run.states[i]);
    mean_axis = run.states.back()[2];
  } else {
    sample(0.0, x0);
  }
  plan_samples_ = samples_.size();
  const Sample last = samples_.back();
  const double v = std::max(last.speed, 1e-9);
  // Straight on along the mean axis; a swaying body axis keeps swaying about it.
  for (std::size_t j = 1; j <= n_ext; ++j) {
    const double dt = static_cast<double>(j) * step, t = last.time + dt;
    const double swayed = sway ? sway->SpiralAngle(t) : 0.0;
    const double sway_rate = sway ? sway->SpiralRate(t) : 0.0;
    samples_.push_back({t, last.x + v * dt * std::cos(mean_axis),
                        last.y + v * dt * std::sin(mean_axis), mean_axis + swayed, sway_rate, v,
                        last.magnitude, 0.0, 0.0, sway_rate, 0.0, last.field_along});
  }
  if (feedback_lag > 0.0) {
    LaggedRiccati(weights, feedback_lag);
    return;
  }
  // The Riccati pass, backward from P_N = Q.
  const Eigen::Matrix2d Q = Eigen::Vector2d(1.0 / (weights.cross_track * weights.cross_track),
                                            1.0 / (weights.heading * weights.heading))
                                .asDiagonal() *
                            step;
  const double R = step / (weights.turn_rate * weights.turn_rate);
  Eigen::Matrix2d P = Q;
  for (std::size_t k = samples_.size(); k-- > 0;) {
    const double vk = samples_[k].speed;
    Eigen::Matrix2d A;
    A << 1.0, vk * step, 0.0, 1.0;
    const Eigen::Vector2d B(0.5 * vk * step * step, step);
    const double denominator = R + B.dot(P * B);
    const Eigen::RowVector2d K = (B.transpose() * P * A) / denominator;
    samples_[k].gain_y = K[0];
    samples_[k].gain_phi = K[1];
    P = Q + A.transpose() * P * (A - B * K);
    P = 0.5 * (P + P.transpose()).eval();
  }
}

void ReferencePath::LaggedRiccati(const Weights& weights, double lag) {
  // x = (e_y, e_φ, u_c), ẋ = (v e_φ, u_c, (u_a − u_c)/τ_m), held u_a over h: with a = 1/τ_m,
  // ρ = e^(−a h), g1 = (1 − ρ)/a = ∫₀ʰ e^(−a s) ds and g2 = (h − g1)/a = ∫₀ʰ∫₀ˢ e^(−a r) dr ds,
  //   A = [1, v h, v g2; 0, 1, g1; 0, 0, ρ],   B = [v (h²/2 − g2); h − g1; 1 − ρ].
  const double h = step_, a = 1.0 / lag, rho = std::exp(-a * h);
  const double g1 = -std::expm1(-a * h) / a;
  // h − g1 = a h²/2 − a² h³/6 + …: by its series when a h is small (the difference cancels).
  const double ah = a * h;
  const double h_minus_g1 = ah < 1e-3 ? a * h * h * (0.5 - ah / 6.0 + ah * ah / 24.0) : h - g1;
  const double g2 = h_minus_g1 / a;
  const Eigen::Matrix3d Q = Eigen::Vector3d(1.0 / (weights.cross_track * weights.cross_track),
                                            1.0 / (weights.heading * weights.heading), 0.0)
                                .asDiagonal() *
                            h;
  const double R = h / (weights.turn_rate * weights.turn_rate);
  Eigen::Matrix3d P = Q;
  for (std::size_t k = samples_.size(); k-- > 0;) {
    const double vk = samples_[k].speed;
    Eigen::Matrix3d A;
    A << 1.0, vk * h, vk * g2, 0.0, 1.0, g1, 0.0, 0.0, rho;
    const Eigen::Vector3d B(vk * (0.5 * h * h - g2), h_minus_g1, 1.0 - rho);
    const double denominator = R + B.dot(P * B);
    const Eigen::RowVector3d K = (B.transpose() * P * A) / denominator;
    samples_[k].gain_y = K[0];
    samples_[k].gain_phi = K[1];
    samples_[k].gain_rate = K[2];
    P = Q + A.transpose() * P * (A - B * K);
    P = 0.5 * (P + P.transpose()).eval();
  }
}

void ReferencePath::FindArrivals(const std::vector<model::Waypoint>& route, std::size_t first) {
  arrivals_.assign(route.size(), std::numeric_limits<double>::quiet_NaN());
  arrival_samples_.assign(route.size(), kNoSample);
  std::size_t next = first;
  for (std::size_t i = 0; i < plan_samples_ && next < route.size(); ++i) {
    const model::Waypoint& w = route[next];
    if ((Eigen::Vector2d(samples_[i].x, samples_[i].y) - w.position).norm() <= w.radius) {
      arrival_samples_[next] = i;
      arrivals_[next++] = samples_[i].time;
    }
  }
}

double ReferencePath::arrival(std::size_t index) const {
  return index < arrivals_.size() ? arrivals_[index] : std::numeric_limits<double>::quiet_NaN();
}

std::size_t ReferencePath::arrival_sample(std::size_t index) const {
  return index < arrival_samples_.size() ? arrival_samples_[index] : kNoSample;
}

void TrackingController::Options::Validate() const {
  auto fail = [](const std::string& what) {
    throw std::invalid_argument("tracking controller: " + what);
  };
  if (!PositiveFinite(reference_step) || reference_step > 0.1) {
    fail("reference_step must be in (0, 0.1] s");
  }
  if (!(std::isfinite(extension) && extension >= 0.0 && extension <= 60.0)) {
    fail("extension must be in [0, 60] s");
  }
  if (!PositiveFinite(search_window)) fail("search_window must be > 0");
  if (!PositiveFinite(route_chord_length)) fail("route_chord_length must be > 0 m");
  if (!PositiveFinite(weights.cross_track) || !PositiveFinite(weights.heading) ||
      !PositiveFinite(weights.turn_rate)) {
    fail("weights must be > 0");
  }
  if (!PositiveFinite(max_turn_rate)) fail("max_turn_rate must be > 0");
  if (!(PositiveFinite(max_approach_angle) && max_approach_angle < 1.5708)) {
    fail("max_approach_angle must be in (0, pi/2) rad");
  }
  if (!(std::isfinite(sway_confidence) && sway_confidence >= 0.0 && sway_confidence <= 1.0)) {
    fail("sway_confidence must be in [0, 1]");
  }
  if (!(std::isfinite(judge_margin_sigmas) && judge_margin_sigmas >= 0.0 &&
        judge_margin_sigmas <= 100.0)) {
    fail("judge_margin_sigmas must be in [0, 100]");
  }
  if (!PositiveFinite(miss_time) || !PositiveFinite(return_turn_rate) ||
      !PositiveFinite(return_gain)) {
    fail("miss_time, return_turn_rate and return_gain must be > 0");
  }
  if (!(std::isfinite(lag_settling_time) && lag_settling_time >= 0.0 &&
        lag_settling_time <= 10.0)) {
    fail("lag_settling_time must be in [0, 10] s");
  }
  estimator.Validate();
}

TrackingController::TrackingController(model::FieldSchedule plan)
    : TrackingController(std::move(plan), Options{}) {}

TrackingController::TrackingController(model::FieldSchedule plan, const Options& options)
    : plan_(std::move(plan)), options_(options), reference_(std::make_unique<ReferencePath>()) {
  options_.Validate();
  if (plan_.empty()) throw std::invalid_argument("tracking controller: the plan is empty");
}

TrackingController::~TrackingController() = default;

void TrackingController::Reset(const ControlContext& context) {
  context.Validate();
  scenario_ = context.scenario;
  const model::Scenario& s = *scenario_;
  const double lag = context.response_lag;
  // Through a lag, the lead leaves the acting field a first-order response of time constant
  // τ (1 − e^(−T/τ)) to the target (τ without a lead): the lag-aware LQR's τ_m.
  feedback_lag_ =
      lag > 0.0 && options_.lag_aware_feedback
          ? (options_.lag_settling_time > 0.0 ? -lag * std::expm1(-options_.lag_settling_time / lag)
                                              : lag)
          : 0.0;
  // A plan made through the plant's lag starts from the field the cell starts on.
  reference_->Build(options_.plan_cell.value_or(s.cell), s.start, plan_, options_.reference_step,
                    options_.extension, options_.weights, nullptr,
                    options_.plan_with_lag ? context.response_lag : 0.0,
                    context.initial_field.value_or(FieldVector::Zero()), feedback_lag_);
  reference_->FindArrivals(s.waypoints, 0);
  estimator_.Reset(context, options_.estimator);
  forces_.emplace(s.cell);
  rotational_drag_ = s.cell.RotationalDrag();
  // α*: where |τ| peaks on (0, π) (independent of |E|: τ ∝ 1 + β|E|), by a scan and golden
  // section.
  {
    const double m = s.field.max_magnitude;
    double best = 0.0, best_torque = 0.0;
    for (int k = 1; k < 3600; ++k) {
      const double a = std::numbers::pi * k / 3600.0;
      const double t = -forces_->Torque(a, m);
      if (t > best_torque) best_torque = t, best = a;
    }
    peak_angle_ = best;
    peak_torque_unit_ = best_torque / (1.0 + s.cell.beta * m);
  }
  {
    // The return's turning radius: the nominal cell's speed / its turn rate at E_max, turning at
    // return_turn_rate without sway (the relative angle from τ⁻¹).
    const double m = s.field.max_magnitude;
    const double alpha =
        RelativeAngleForTorque(s.cell.RotationalDrag() * options_.return_turn_rate, m);
    const auto rates = model::OverdampedDynamics(s.cell).Rates(
        0.0, m * FieldVector(std::cos(alpha), -std::sin(alpha)));
    return_radius_ = rates.head<2>().norm() / std::max(std::abs(rates[2]), 1e-9);
  }
  tick_ = context.tick_period;
  miss_samples_ = static_cast<std::size_t>(std::ceil(options_.miss_time / options_.reference_step));
  max_step_ = s.field.max_rate ? *s.field.max_rate * tick_ * (1.0 - 1e-9)
                               : std::numeric_limits<double>::infinity();
  free_start_ = !context.initial_field.has_value();
  field_off_ = options_.field_off_until_first_frame ||
               (options_.field_off_near_walls && StartNearerThanTurnRound(s));
  // The blind field's direction: along the route's chord where the plan's first field would turn
  // one of the sway's extreme start axes away from the route.
  blind_along_route_ = false;
  if (options_.blind_field_along_route && free_start_ && !field_off_) {
    const std::vector<ReferencePath::Sample>& ref = reference_->samples();
    const std::size_t last = std::max<std::size_t>(reference_->plan_samples(), 1) - 1;
    const Eigen::Vector2d p0(ref[0].x, ref[0].y);
    Eigen::Vector2d chord(std::cos(s.start.heading), std::sin(s.start.heading));
    for (std::size_t j = 1; j <= last; ++j) {
      const Eigen::Vector2d d = Eigen::Vector2d(ref[j].x, ref[j].y) - p0;
      if (d.norm() >= options_.route_chord_length || j == last) {
        if (d.squaredNorm() > 0.0) chord = d.normalized();
        break;
      }
    }
    route_direction_ = chord;
    blind_along_route_ = FieldTurnsAStartAwayFromRoute(
        s.start.heading, context.sway ? SwayExtremeAngle(*context.sway) : 0.0,
        std::atan2(chord.y(), chord.x()), plan_.FieldAt(0.0));
  }
  field_ = context.initial_field.value_or(FieldVector::Zero());
  acting_ = acting_at_tick_ = field_;  // the plant's: the cell acts on the field it starts with
  lag_decay_ = lag > 0.0 ? std::exp(-tick_ / lag) : 0.0;
  lag_lead_ = lag > 0.0 && options_.lag_settling_time > 0.0
                  ? 1.0 / -std::expm1(-options_.lag_settling_time / lag)
                  : 1.0;
  first_ = true;
  index_ = 0;
  tracking_error_ = 0.0;
  returning_ = false;
  // The own judge's discs and windows: the estimate's error taken off each radius and each
  // heading tolerance (at most half of it), so that a pass the plant's judge, on the true
  // centre and the direction of travel, could see outside is not passed.
  const double margin = options_.judge_margin_sigmas * context.position_noise;
  const double angle_margin = options_.judge_margin_sigmas * context.angle_noise;
  judged_waypoints_ = s.waypoints;
  for (model::Waypoint& w : judged_waypoints_) {
    w.radius = std::max(w.radius - margin, 0.5 * w.radius);
    w.heading_tolerance = std::max(w.heading_tolerance - angle_margin, 0.5 * w.heading_tolerance);
  }
  judge_.emplace(judged_waypoints_);
  finished_ = false;
}

void TrackingController::SwapReference(std::unique_ptr<ReferencePath>& reference) noexcept {
  reference_.swap(reference);
  index_ = std::numeric_limits<std::size_t>::max();  // search the new one from its start
  returning_ = false;
}

std::size_t TrackingController::next_waypoint() const {
  return judge_ ? judge_->next() : 0;
}

double TrackingController::ReturnRate(const StateEstimate& est,
                                      const model::Waypoint& w) const noexcept {
  Eigen::Vector2d aim = w.position;
  if (w.heading) {
    // Approached along the window: from a turning diameter behind it, until the bearing is
    // inside the window.
    const Eigen::Vector2d u(std::cos(*w.heading), std::sin(*w.heading));
    const Eigen::Vector2d to = w.position - est.position;
    const double bearing = std::atan2(to.y(), to.x());
    if (std::abs(model::WrapAngle(bearing - *w.heading)) > w.heading_tolerance) {
      aim = w.position - 2.0 * return_radius_ * u;
    }
  }
  const Eigen::Vector2d to = aim - est.position;
  const double error = model::WrapAngle(std::atan2(to.y(), to.x()) - est.body_angle);
  // A disc (radius r, half the waypoint's) that lies inside the turning circle (radius R, its
  // centre R to the side of the cell) cannot be reached by turning toward it: straight on until
  // the disc reaches outside it, |c − aim| ≥ R − r, i.e. d² − 2 d R |sin e| + 2 R r − r² ≥ 0.
  const double d = to.norm(), R = return_radius_, r = 0.5 * w.radius;
  if (d * d - 2.0 * d * R * std::abs(std::sin(error)) + 2.0 * R * r - r * r < 0.0) return 0.0;
  return std::clamp(options_.return_gain * error, -options_.return_turn_rate,
                    options_.return_turn_rate);
}

double TrackingController::RelativeAngleForTorque(double torque, double magnitude) const noexcept {
  // T(α) = −τ(α, m) rises from 0 at α = 0 to its peak at α*.
  const double target = std::abs(torque);
  double lo = 0.0, hi = peak_angle_;
  if (-forces_->Torque(hi, magnitude) <= target) {
    lo = hi;
  } else {
    for (int k = 0; k < 40; ++k) {
      const double mid = 0.5 * (lo + hi);
      if (-forces_->Torque(mid, magnitude) < target) {
        lo = mid;
      } else {
        hi = mid;
      }
    }
  }
  const double alpha = 0.5 * (lo + hi);
  return torque > 0.0 ? -alpha : alpha;
}

FieldVector TrackingController::Update(const Measurement& m) noexcept {
  const model::Scenario& s = *scenario_;
  const StateEstimate& est = estimator_.Update(m);
  const std::vector<ReferencePath::Sample>& ref = reference_->samples();
  FieldVector target;
  if (!est.valid) {
    // Before the first frame: the field off when the start is free (it is switched on at the
    // first frame, whole, toward the axis the camera saw), else the plan's field, open loop.
    if (free_start_ && field_off_) {
      field_ = FieldVector::Zero();
      acting_at_tick_ = acting_;
      acting_ *= lag_decay_;
      estimator_.Applied(field_);
      return field_;
    }
    target = plan_.FieldAt(m.time);
    if (blind_along_route_) target = target.norm() * route_direction_;
  } else {
    // Progress: the nearest sample ahead within the window.
    const bool swapped = index_ == std::numeric_limits<std::size_t>::max();
    const std::size_t from = swapped ? 0 : index_;
    const double window = swapped ? kSwapSearch : options_.search_window;
    const std::size_t to = std::min(
        ref.size() - 1, from + static_cast<std::size_t>(std::ceil(window / reference_->step())));
    std::size_t best = from;
    double best_d = std::numeric_limits<double>::infinity();
    for (std::size_t j = from; j <= (returning_ ? from : to); ++j) {
      const double d = (est.position - Eigen::Vector2d(ref[j].x, ref[j].y)).squaredNorm();
      if (d < best_d) best_d = d, best = j;
    }
    index_ = best;
    tracking_error_ = std::sqrt(best_d);
    const std::size_t next = judge_->next();
    if (options_.return_to_missed && !returning_ && next < s.waypoints.size()) {
      const std::size_t a = reference_->arrival_sample(next);
      // The disc itself missed (not only its heading window, which the plant judges on the
      // direction of travel, later): the estimated centre never inside it.
      // Or a plan that does not reach it (a re-plan's window ended before it), run out.
      returning_ = a != ReferencePath::kNoSample
                       ? index_ > a + miss_samples_ && judge_->results()[next].miss > 0.0
                       : index_ >= reference_->plan_samples() + miss_samples_;
    }
    const ReferencePath::Sample& r = ref[index_];
    const Eigen::Vector2d normal(-std::sin(r.heading), std::cos(r.heading));
    const double ey = (est.position - Eigen::Vector2d(r.x, r.y)).dot(normal);
    const double ephi = model::WrapAngle(est.body_angle - r.heading);
    // The LQR law u = −K_y e_y − K_φ e_φ = −K_φ (e_φ − χ(e_y)) with χ = −(K_y / K_φ) e_y, the
    // approach angle, saturated smoothly at ± max_approach_angle so that a cell far off the
    // path heads back to it at a bounded angle instead of turning round.
    const double chi_max = options_.max_approach_angle;
    const double slope = r.gain_phi > 0.0 ? r.gain_y / r.gain_phi : 0.0;
    const double chi = -chi_max * (2.0 / std::numbers::pi) *
                       std::atan((std::numbers::pi / 2.0) * slope * ey / chi_max);
    const bool cancel = options_.cancel_sway && est.phase_confidence >= options_.sway_confidence;
    // The sway the cilia need not supply: the estimated one, else the plan's (0 without one).
    const double sway_rate = cancel ? est.sway_rate : r.sway_rate;
    const double k_torque = std::clamp(est.torque_scale, 0.5, 1.5);
    double feedback = -r.gain_phi * model::WrapAngle(ephi - chi);
    double lead = 0.0;
    if (feedback_lag_ > 0.0) {
      // The acting turn rate's error: what the cilia turn the axis at under E_c, plus the sway,
      // against the plan's; and the plan's cilia rate d = ω_i − φ̄' led by τ_m ḋ.
      const double m_c = acting_.norm();
      const double cilia =
          m_c > 0.0
              ? k_torque *
                    forces_->Torque(
                        model::WrapAngle(est.body_angle - std::atan2(acting_.y(), acting_.x())),
                        m_c) /
                    rotational_drag_
              : 0.0;
      feedback -= r.gain_rate * (cilia + sway_rate - r.turn_rate);
      const ReferencePath::Sample& ahead = ref[std::min(index_ + 1, ref.size() - 1)];
      const double h = reference_->step();
      const double sway_acceleration =
          cancel ? est.sway_acceleration : (ahead.sway_rate - r.sway_rate) / h;
      lead = feedback_lag_ * ((ahead.turn_rate - r.turn_rate) / h - sway_acceleration);
    }
    const double u = std::clamp(feedback, -options_.max_turn_rate, options_.max_turn_rate);
    double rate = r.turn_rate + u + lead;
    if (returning_) rate = ReturnRate(est, s.waypoints[next]);
    const double torque = rotational_drag_ * (rate - sway_rate) / k_torque;
    // The plan's magnitude, raised where the torque asked for needs more (τ_peak ∝ 1 + β|E|),
    // with a tenth in hand.
    const double needed =
        (std::abs(torque) / (0.9 * peak_torque_unit_) - 1.0) / std::max(s.cell.beta, 1e-12);
    const double magnitude = returning_ ? s.field.max_magnitude
                                        : std::clamp(std::max(r.magnitude, needed),
                                                     s.field.min_magnitude, s.field.max_magnitude);
    const double alpha = RelativeAngleForTorque(torque, magnitude);
    const double psi = est.body_angle - alpha;
    target = magnitude * FieldVector(std::cos(psi), std::sin(psi));
    if (options_.follow_plans_field_side && r.field_along < 0.0 &&
        !(next < s.waypoints.size() &&
          ObstacleInTheWay(s, est.position, s.waypoints[next].position))) {
      // α and sign(α) π − α turn and push the cell alike (Eqs. 5, 6): where the plan holds its
      // field behind the axis, so does the target — the mirror image of E* in the line across
      // the axis — unless an obstacle stands on the straight way to the next waypoint.
      const FieldVector axis(std::cos(est.body_angle), std::sin(est.body_angle));
      target -= 2.0 * target.dot(axis) * axis;
    }

    judge_->Add(m.time, model::Pose{est.position.x(), est.position.y(), est.body_angle});
    if (returning_ && judge_->next() != next) returning_ = false;
    if (index_ + 1 >= ref.size() ||
        (index_ + 1 >= reference_->plan_samples() && judge_->Complete())) {
      finished_ = true;
    }
  }
  if (!target.allFinite()) target = field_;
  // Through a response lag the target is the acting field's: lead it (but not a free start's
  // first field, which switches the field on).
  if (lag_lead_ != 1.0 && !(first_ && free_start_))
    target = acting_ + lag_lead_ * (target - acting_);
  // The electrodes' rules, by construction: the step toward the target within max_rate·Δ
  // (the straight line in the field plane, as the plan's own field moves between its nodes),
  // then E_max.
  FieldVector command = target;
  if (!(first_ && free_start_)) {
    const FieldVector step = target - field_;
    const double n = step.norm();
    if (n > max_step_) command = field_ + step * (max_step_ / n);
  }
  const double cn = command.norm();
  if (cn > s.field.max_magnitude) command *= s.field.max_magnitude / cn;
  first_ = false;
  field_ = command;
  // The acting field at the next tick, the command held over this one (plant.hpp's exact rule).
  acting_at_tick_ = acting_;
  acting_ = command + (acting_ - command) * lag_decay_;
  estimator_.Applied(command);
  return command;
}

}  // namespace galvaplan::control
