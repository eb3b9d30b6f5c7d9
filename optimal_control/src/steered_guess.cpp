#include "steered_guess.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "galvaplan/model/analysis.hpp"
#include "galvaplan/model/dynamics.hpp"
#include "galvaplan/model/integrators.hpp"

namespace galvaplan::optimal_control::detail {
namespace {

using model::FieldVector;
using model::OverdampedDynamics;

// The field's angle from the heading on the arcs: the examples' minimum-time optima hold 62–72°
// (the terminal speed peaks near there: 1,588 µm/s at 70°, 1,555 at 80° past the kink).
constexpr double kArcFieldAngle = 70.0 * std::numbers::pi / 180.0;
// The weave's overshoot of the heading past the bearing to the waypoint before the side flips.
constexpr double kWeaveOvershoot = 60.0 * std::numbers::pi / 180.0;
// While the field swings to the other side (more than kSwingAngle from its target) its
// magnitude heads for this fraction of E_max, so the swing is shorter than a rotation at E_max
// and faster than the chord through E ≈ 0 (in the prototype, on the four free-space examples:
// 26–55 iterations after it against 16–32 at full magnitude, whose straight leg ends on an
// optimum 1.7 % slower).
constexpr double kSwingMagnitude = 0.4;
constexpr double kSwingAngle = 0.5;  // rad
// Integration step of the law (one Dormand–Prince step of model::OverdampedStepper, the field
// linear across it) and of its predictions [s];
// the predictions run every kPredictEvery steps, at most kPredictHorizon ahead and at most
// kPredictTurn of heading change (an arc that hits only after a full circle is no way there).
constexpr double kStep = 2e-3;
constexpr double kPredictStep = 1e-2;
constexpr int kPredictEvery = 5;
constexpr double kCommitSlack = 0.1;  // s
constexpr double kPredictHorizon = 3.0;
constexpr double kPredictTurn = 3.2;
// Schedule rows every kRowInterval (the field is piecewise linear between them).
constexpr double kRowInterval = 1e-2;
// A leg the law has not finished within kLegTimeBase + kLegTimeFactor × (its length at the
// aligned cruise speed) is a miss: a generous budget (the law swims about twice the cruise
// speed), which bounds the cost of a law that circles its waypoint.
constexpr double kLegTimeBase = 1.0;  // s
constexpr double kLegTimeFactor = 3.0;

class SteeringLaw {
 public:
  SteeringLaw(const model::Scenario& s, double step)
      : stepper_(OverdampedDynamics(s.cell)),
        e_max_(s.field.max_magnitude),
        e_min_(s.field.min_magnitude),
        // A hair under the limit, so rows 10 ms apart in floating point stay within it.
        max_step_(s.field.max_rate ? (1.0 - 1e-6) * *s.field.max_rate * step
                                   : std::numeric_limits<double>::infinity()),
        step_(step) {}

  // The field at E_max on side `side` of heading `heading`.
  [[nodiscard]] FieldVector Target(double heading, int side) const {
    const double psi = heading + side * kArcFieldAngle;
    return e_max_ * FieldVector(std::cos(psi), std::sin(psi));
  }

  // One step: the field toward its target within the rate limit, then the state.
  void Step(OverdampedDynamics::State& x, FieldVector& e, int side) const {
    const FieldVector target = Target(x[2], side);
    const FieldVector before_step = e;
    if (!std::isfinite(max_step_)) {
      e = target;
    } else {
      const double angle = std::atan2(e.y(), e.x());
      const double turn =
          std::remainder(std::atan2(target.y(), target.x()) - angle, 2.0 * std::numbers::pi);
      const double before = e.norm();
      const bool swinging = std::abs(turn) > kSwingAngle;
      const double wanted = swinging ? std::max(kSwingMagnitude * e_max_, e_min_) : e_max_;
      const double share = swinging ? 0.5 * max_step_ : max_step_;
      const double dm = std::clamp(wanted - before, -share, share);
      const double magnitude = before + dm;
      // |ΔE|² = dm² + 2 m₁m₂(1 − cos Δψ) ≤ dm² + max(m₁, m₂)² Δψ²: within max_step_ when
      // Δψ ≤ √(max_step_² − dm²) / max(m₁, m₂).
      const double reach = std::sqrt(std::max(0.0, max_step_ * max_step_ - dm * dm)) /
                           std::max(std::max(before, magnitude), 1e-9);
      const double psi = angle + std::clamp(turn, -reach, reach);
      e = magnitude * FieldVector(std::cos(psi), std::sin(psi));
    }
    // The field linear across the step, as the schedule written from these rows has it.
    x = stepper_.Step(x, before_step, e, step_);
  }

  // Time until the disc (centre, radius) is hit holding `side`; +∞ if not within the horizon.
  [[nodiscard]] double HitTime(OverdampedDynamics::State x, FieldVector e, int side,
                               const Eigen::Vector2d& centre, double radius) const {
    const double heading = x[2];
    for (double t = step_; t <= kPredictHorizon; t += step_) {
      Step(x, e, side);
      if ((x.head<2>() - centre).norm() <= radius) return t;
      if (std::abs(x[2] - heading) > kPredictTurn) break;
    }
    return std::numeric_limits<double>::infinity();
  }

 private:
  model::OverdampedStepper stepper_;
  double e_max_, e_min_, max_step_, step_;
};

}  // namespace

std::optional<model::FieldSchedule> SteeredSchedule(const model::Scenario& s,
                                                    double waypoint_margin, double obstacle_margin,
                                                    double chamber_margin, std::string* why) {
  // Empty while the path keeps clear of the walls and the obstacles.
  const auto collision = [&](const Eigen::Vector2d& p, double t) -> std::string {
    std::ostringstream os;
    os.precision(3);
    if (s.chamber && !(p.x() >= s.chamber->x_min + chamber_margin &&
                       p.x() <= s.chamber->x_max - chamber_margin &&
                       p.y() >= s.chamber->y_min + chamber_margin &&
                       p.y() <= s.chamber->y_max - chamber_margin)) {
      os << "its path leaves the chamber at t = " << t << " s";
      return os.str();
    }
    for (std::size_t j = 0; j < s.obstacles.size(); ++j) {
      if ((p - s.obstacles[j].centre).norm() < s.obstacles[j].radius + obstacle_margin) {
        os << "its path enters obstacle " << j << " at t = " << t << " s";
        return os.str();
      }
    }
    return {};
  };
  const SteeringLaw law(s, kStep), prediction(s, kPredictStep);
  const double cruise = model::TerminalSpeed(s.cell, 0.0, s.field.max_magnitude);
  const double time_limit = s.max_duration.value_or(std::numeric_limits<double>::infinity());
  OverdampedDynamics::State x{s.start.x, s.start.y, s.start.heading};
  std::vector<model::FieldSchedule::Row> rows;
  double t = 0.0;
  int side = 0;
  FieldVector e = FieldVector::Zero();
  for (std::size_t k = 0; k < s.waypoints.size(); ++k) {
    const model::Waypoint& w = s.waypoints[k];
    const double radius = (1.0 - waypoint_margin) * w.radius;
    const double leg_budget =
        kLegTimeBase + kLegTimeFactor * (w.position - x.head<2>()).norm() / cruise;
    const double leg_start = t;
    // After a predicted hit the side is held until then (plus kCommitSlack); should the law's own
    // path miss after all, predictions resume.
    double committed_until = -1.0;
    // Holding the side continues the last hold prediction, which missed: it needs predicting
    // again only after the side changed (or at a leg's start).
    bool predict_hold = true;
    for (int step = 0; (x.head<2>() - w.position).norm() > radius; ++step) {
      const Eigen::Vector2d d = w.position - x.head<2>();
      const double bearing_error =
          std::remainder(std::atan2(d.y(), d.x()) - x[2], 2.0 * std::numbers::pi);
      if (side == 0) {  // the first step: the field already on the waypoint's side
        side = bearing_error >= 0.0 ? 1 : -1;
        e = law.Target(x[2], side);
      }
      if (t > committed_until && step % kPredictEvery == 0) {
        const double hold = predict_hold ? prediction.HitTime(x, e, side, w.position, radius)
                                         : std::numeric_limits<double>::infinity();
        const double flip = prediction.HitTime(x, e, -side, w.position, radius);
        predict_hold = false;
        if (std::isfinite(flip) && flip < hold) {
          side = -side;
          committed_until = t + flip + kCommitSlack;
          predict_hold = true;
        } else if (std::isfinite(hold)) {
          committed_until = t + hold + kCommitSlack;
          predict_hold = true;
        } else if (side * bearing_error < -kWeaveOvershoot) {
          side = -side;
          predict_hold = true;
        }
      }
      if (rows.empty() || t - rows.back().time >= kRowInterval - 1e-12) rows.push_back({t, e});
      law.Step(x, e, side);
      t += kStep;
      if (t - leg_start > leg_budget || t > time_limit || !x.allFinite()) {
        if (why) *why = "it misses waypoint " + std::to_string(k);
        return std::nullopt;
      }
      if (std::string hit = collision(x.head<2>(), t); !hit.empty()) {
        if (why) *why = std::move(hit);
        return std::nullopt;
      }
    }
  }
  // The field held a little past the last arrival, so a re-simulation on another integrator
  // still reaches the last disc within the schedule.
  rows.push_back({t, e});
  rows.push_back({t + 2.0 * kRowInterval, e});
  return model::FieldSchedule(std::move(rows));
}

}  // namespace galvaplan::optimal_control::detail
