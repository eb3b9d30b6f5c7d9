// The closed-loop plant; the model is at the top of plant.hpp.
#include "galvaplan/model/plant.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <string>

#include "etdrk4.hpp"

namespace galvaplan::model {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

// A uniform number in [0, 1) from 53 random bits (the same on every platform).
double Uniform01(std::mt19937_64& rng) {
  return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}
// 1 + s·U[−1, 1).
double Factor(std::mt19937_64& rng, double spread) {
  return 1.0 + spread * (2.0 * Uniform01(rng) - 1.0);
}

double Wrap(double angle) {
  return std::remainder(angle, kTwoPi);
}

}  // namespace

PlantCell DrawPlantCell(const Scenario& scenario, std::uint64_t seed, std::uint64_t index) {
  const PlantOptions& o = scenario.plant;
  const std::uint64_t cell_seed = StreamSeed(seed, index);
  PlantCell c;

  std::mt19937_64 sway_rng(StreamSeed(cell_seed, 1));
  c.sway = o.sway;
  c.sway_parameters.spiral = o.sway;
  c.sway_parameters.phase = kTwoPi * Uniform01(sway_rng);
  c.sway_parameters.angular_velocity =
      o.sway_angular_velocity * Factor(sway_rng, o.sway_angular_velocity_spread);
  c.sway_parameters.amplitude_x = 1.0;
  c.sway_parameters.amplitude_y = o.sway_amplitude * Factor(sway_rng, o.sway_amplitude_spread);
  c.sway_parameters.noise_magnitude = o.noise_magnitude;

  std::mt19937_64 mismatch_rng(StreamSeed(cell_seed, 2));
  bool valid = false;
  for (int attempt = 0; attempt < 1000 && !valid; ++attempt) {
    c.cell = scenario.cell;
    c.cell.beta *= Factor(mismatch_rng, o.mismatch_fraction);
    c.cell.f0n *= Factor(mismatch_rng, o.mismatch_fraction);
    c.cell.half_length *= Factor(mismatch_rng, o.mismatch_fraction);
    c.cell.half_width *= Factor(mismatch_rng, o.mismatch_fraction);
    valid = c.cell.IsValid();
  }
  if (!valid) {
    throw ScenarioError(
        "plant.mismatch_fraction: no valid cell (0 < l < R < L) in 1000 draws about the "
        "scenario's cell; lower the fraction or widen the cell");
  }

  std::mt19937_64 start_rng(StreamSeed(cell_seed, 3));
  const double r = o.start_error * std::sqrt(Uniform01(start_rng));
  const double a = kTwoPi * Uniform01(start_rng);
  const double dh = o.start_heading_error * (2.0 * Uniform01(start_rng) - 1.0);
  c.start = {scenario.start.x + r * std::cos(a), scenario.start.y + r * std::sin(a),
             scenario.start.heading + dh};

  c.noise_seed = StreamSeed(cell_seed, 4);
  c.camera_seed = StreamSeed(cell_seed, 5);
  return c;
}

// The cell's dynamics and its ETDRK4 stepper, rebuilt in place for every cell.
class Plant::Stepper {
 public:
  void Rebuild(const CellParameters& p) {
    core_.reset();
    dynamics_.emplace(p);
    core_.emplace(*dynamics_);
  }
  [[nodiscard]] const FullDynamics& dynamics() const { return *dynamics_; }
  template <typename Forcing>
  void Advance(double t, const FullDynamics::State& y, double h, Forcing&& forcing,
               FullDynamics::State& out) {
    core_->Advance(t, y, h, forcing, out);
  }

 private:
  std::optional<FullDynamics> dynamics_;
  std::optional<detail::Etdrk4> core_;
};

Plant::Plant(const Scenario& scenario, double max_time)
    : scenario_(scenario),
      waypoints_(scenario.waypoints),
      constraints_(scenario.chamber, scenario.obstacles) {
  scenario.Validate();
  if (!std::isfinite(max_time) || max_time <= 0.0 || max_time > 1e5) {
    throw std::invalid_argument("Plant: max_time must be in (0, 1e5] s, got " +
                                std::to_string(max_time));
  }
  const PlantOptions& o = scenario.plant;
  period_ = 1.0 / o.actuator_rate;
  max_time_ = max_time;
  stepper_ = std::make_unique<Stepper>();
  stepper_->Rebuild(scenario.cell);
  sway_ = std::make_unique<SwayPath>();
  // Size the noise path once, for the longest run.
  SwayParameters sizing;
  sizing.noise_magnitude = 1.0;
  sway_->Reset(sizing, max_time_, 0);
  pending_.resize(static_cast<std::size_t>(std::ceil(o.camera_latency * o.camera_rate)) + 2);
  judge_headings_ = false;
  for (const Waypoint& w : scenario.waypoints)
    judge_headings_ = judge_headings_ || w.heading.has_value();
  judge_headings_ = judge_headings_ && o.sway;
  if (judge_headings_) {
    const double longest =
        kTwoPi / (o.sway_angular_velocity * (1.0 - o.sway_angular_velocity_spread));
    const auto max_delay = static_cast<std::size_t>(std::ceil(0.5 * longest / period_)) + 1;
    history_.resize(2 * max_delay + 1);
  }
}

Plant::~Plant() = default;

const CameraFrame* Plant::latest_frame() const {
  return has_latest_ ? &latest_ : nullptr;
}

void Plant::Reset(const PlantCell& cell, const std::optional<FieldVector>& initial_field) {
  cell_ = cell;
  stepper_->Rebuild(cell.cell);
  SwayParameters sway = cell.sway_parameters;
  sway.spiral = cell.sway;
  sway_->Reset(sway, max_time_, cell.noise_seed);
  camera_rng_.seed(cell.camera_seed);
  normal_.reset();

  state_ = FullDynamics::AtRest(cell.start.x, cell.start.y, cell.start.heading);
  time_ = 0.0;
  ticks_ = 0;
  const double e_max = scenario_.field.max_magnitude;
  free_start_ = !initial_field.has_value();
  applied_ = initial_field && initial_field->allFinite() ? *initial_field : FieldVector::Zero();
  if (applied_.norm() > e_max) applied_ *= e_max / applied_.norm();
  acting_ = applied_;
  clipped_ = 0;
  frames_taken_ = 0;
  pending_head_ = pending_count_ = 0;
  has_latest_ = false;
  waypoints_.Reset();
  constraints_.Reset();
  status_ = violation_ = Status::kRunning;
  decided_time_ = violation_time_ = 0.0;
  delay_ticks_ = 0;
  if (judge_headings_ && cell.sway) {
    delay_ticks_ = std::lround(0.5 * sway.Period() / period_);
    if (2 * static_cast<std::size_t>(delay_ticks_) + 1 > history_.size()) {
      throw std::logic_error("Plant::Reset: the cell's sway period exceeds the plant's options");
    }
  }
  spiral_now_ = sway_->SpiralAngle(0.0);
  body_angle_ = sway_->AxisAngle(0.0, state_[FullDynamics::kHeading]);
  Record();
}

void Plant::Step(const FieldVector& command) {
  if (time_ + period_ > max_time_ * (1.0 + 1e-12)) {
    throw std::logic_error("Plant::Step beyond the max_time the plant was built for");
  }
  // The electrodes: toward the command within the rate limit, then within E_max.
  const double e_max = scenario_.field.max_magnitude;
  const bool finite = command.allFinite();
  FieldVector next = applied_;
  if (finite) {
    FieldVector d = command - applied_;
    if (scenario_.field.max_rate && !free_start_) {
      const double limit = *scenario_.field.max_rate * period_;
      const double n = d.norm();
      if (n > limit) d *= limit / n;
    }
    next = applied_ + d;
    const double m = next.norm();
    if (m > e_max) next *= e_max / m;
  }
  if (!finite || (next - command).norm() > 1e-9 * e_max) ++clipped_;
  applied_ = next;
  free_start_ = free_start_ && applied_.isZero();  // the field stays off until switched on

  // The cell, under the field it acts on (the lag is exact: E_a is held over the period). The
  // stages ask at t0, t0 + Δ/2 (twice) and t0 + Δ: the sway's spiral angle is evaluated once
  // for each of those times (t0's is the previous step's end).
  const double tau = scenario_.plant.response_lag;
  const double t0 = time_, t_half = t0 + 0.5 * period_;
  const double t1 = static_cast<double>(ticks_ + 1) * period_;
  const FieldVector held = applied_, acting0 = acting_;
  auto acting_at = [&](double t) -> FieldVector {
    if (tau <= 0.0) return held;
    return held + (acting0 - held) * std::exp(-(t - t0) / tau);
  };
  const FullDynamics& dyn = stepper_->dynamics();
  const SwayPath& sway = *sway_;
  const double spiral0 = spiral_now_, spiral_half = sway.SpiralAngle(t_half);
  spiral_now_ = sway.SpiralAngle(t1);
  auto forcing = [&](double t, double heading, bool) {
    const double spiral = t == t0 ? spiral0 : (t == t_half ? spiral_half : spiral_now_);
    return dyn.Forcing((heading + spiral) * (1.0 + sway.Noise(t)), acting_at(t));
  };
  FullDynamics::State next_state;
  stepper_->Advance(t0, state_, period_, forcing, next_state);
  state_ = next_state;
  ++ticks_;
  time_ = t1;
  acting_ = acting_at(time_);
  body_angle_ = (state_[FullDynamics::kHeading] + spiral_now_) * (1.0 + sway.Noise(time_));
  Record();
}

void Plant::Record() {
  const double x = state_[FullDynamics::kX], y = state_[FullDynamics::kY];
  if (status_ == Status::kRunning && violation_ == Status::kRunning) {
    constraints_.Add(time_, Pose{x, y, body_angle_});
    if (constraints_.Violated()) {
      violation_ = constraints_.TouchedObstacle() ? Status::kCollision : Status::kChamber;
      violation_time_ = time_;
    }
  }
  // The waypoints, judged delay_ticks_ behind on the direction of travel. A violation decides
  // the run when the judge reaches its moment with a waypoint still to reach: what the cell
  // does after it completed the route is not judged, with a delay or without.
  const auto judge = [&](double t, const Pose& pose) {
    if (status_ != Status::kRunning) return;
    if (violation_ != Status::kRunning && t >= violation_time_) {
      status_ = violation_;
      decided_time_ = violation_time_;
      return;
    }
    waypoints_.Add(t, pose);
  };
  if (delay_ticks_ == 0) {
    judge(time_, Pose{x, y, body_angle_});
  } else {
    const std::size_t n = history_.size();
    const auto at = [&](long k) -> const Sample& {
      return history_[static_cast<std::size_t>(k) % n];
    };
    history_[static_cast<std::size_t>(ticks_) % n] = {time_, x, y, body_angle_};
    const long j = ticks_ - delay_ticks_;
    if (j >= 0) {
      const Sample& s = at(j);
      const Sample& ahead = at(ticks_);
      const Sample& behind = at(std::max(0L, j - delay_ticks_));
      const double dx = ahead.x - behind.x, dy = ahead.y - behind.y;
      const double travel = dx != 0.0 || dy != 0.0 ? std::atan2(dy, dx) : s.body;
      judge(s.t, Pose{s.x, s.y, travel});
    }
  }
  if (status_ == Status::kRunning && waypoints_.Complete()) {
    status_ = Status::kSucceeded;
    decided_time_ = waypoints_.results().empty() ? time_ : waypoints_.results().back().time;
  }

  // The camera: take a frame when one is due, deliver those whose latency has passed.
  const PlantOptions& o = scenario_.plant;
  const double slack = 1e-9 * period_;
  if (time_ >= static_cast<double>(frames_taken_) / o.camera_rate - slack) {
    ++frames_taken_;
    CameraFrame frame;
    frame.time = time_;
    frame.position = {x + o.position_noise * normal_(camera_rng_),
                      y + o.position_noise * normal_(camera_rng_)};
    frame.body_angle = Wrap(body_angle_ + o.angle_noise * normal_(camera_rng_));
    if (pending_count_ == pending_.size()) {  // cannot happen: sized for the latency
      pending_head_ = (pending_head_ + 1) % pending_.size();
      --pending_count_;
    }
    pending_[(pending_head_ + pending_count_) % pending_.size()] = {time_ + o.camera_latency,
                                                                    frame};
    ++pending_count_;
  }
  while (pending_count_ > 0 && pending_[pending_head_].deliver_at <= time_ + slack) {
    latest_ = pending_[pending_head_].frame;
    has_latest_ = true;
    pending_head_ = (pending_head_ + 1) % pending_.size();
    --pending_count_;
  }
}

}  // namespace galvaplan::model
