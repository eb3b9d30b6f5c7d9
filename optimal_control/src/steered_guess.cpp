#include "steered_guess.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "galvaplan/model/analysis.hpp"
#include "galvaplan/model/dynamics.hpp"
#include "galvaplan/model/integrators.hpp"
#include "initial_guess.hpp"

namespace galvaplan::optimal_control::detail {
namespace {

using model::FieldVector;
using model::OverdampedDynamics;

// The field's angle from the heading on the arcs: the examples' minimum-time optima hold 61–74°
// (the terminal speed peaks near there: 1,588 µm/s at 70°, 1,555 at 80° past the kink).
constexpr double kArcFieldAngle = 70.0 * std::numbers::pi / 180.0;
// While the field swings to the other side (more than kSwingAngle from its target) its
// magnitude heads for this fraction of E_max: a swing between a rotation at E_max (slow) and the
// chord through E ≈ 0 (the cell stalls). In the law's prototype, on the four free-space examples,
// floors 1.0/0.7/0.4 gave the zigzag 32/40/55 iterations and the straight run a 1.7 % slower
// optimum at 1.0 and 0.7.
constexpr double kSwingMagnitude = 0.4;
constexpr double kSwingAngle = 0.5;  // rad
// The law's step [s]: one Dormand–Prince step of model::OverdampedStepper with the field linear
// across it — exactly the schedule written from the rows, one per step — and the same step in
// the searches, so a manoeuvre found hits as predicted. At ~4.3 rad/s of turn a step turns
// 0.09 rad; halving it cost 2.7× (zigzag 25.6 against 9.4 ms) for guesses no better (40
// random chains: the same sum of durations within 0.1 %).
constexpr double kStep = 2e-2;
// Search: the first arc held 0, 0.1, …, kMaxHold s (every kHoldStepsPerBranch steps), then
// the other side; each branch followed for at most kPredictHorizon and kPredictTurn of heading
// (more than a half turn: a waypoint inside the arc's circle needs the far way round); around
// each local minimum of the branches' closest approach below kNearMiss, every step (a disc tens
// of µm wide falls easily between branches 0.1 s apart; at 10 ms steps 100 µm lost the U-turn).
constexpr double kMaxHold = 1.5;  // s
constexpr int kHoldStepsPerBranch = 5;
constexpr int kBranches = static_cast<int>(kMaxHold / (kHoldStepsPerBranch * kStep)) + 1;
constexpr double kPredictHorizon = 3.0;  // s
constexpr double kPredictTurn = 5.5;     // rad
constexpr double kNearMiss = 200e-6;     // m
// A manoeuvre's score: its time plus kArrivalWeight × the time the next leg needs to turn from
// the arrival heading toward its waypoint at the arcs' turn rate (greedy arrivals pointing away
// from the next waypoint: the optima from the law summed over 40 random chains 15 % slower than
// from the straight legs; with the penalty 8 %, before the loop check below).
constexpr double kArrivalWeight = 1.0;
// Without a manoeuvre that hits, the law weaves — the side flips once the heading has overshot
// the bearing to the waypoint by kWeaveOvershoot — and searches again after kReplanAfter.
constexpr double kWeaveOvershoot = 60.0 * std::numbers::pi / 180.0;
constexpr double kReplanAfter = 0.1;  // s
// A manoeuvre in force is searched anew when it is kCommitSlack past its predicted hit.
constexpr double kCommitSlack = 0.1;  // s
// A leg whose heading spans more than the initial bearing error to its waypoint plus kLoopSlack
// loops: such guesses put random chains on slower optima (slack 2.0/2.5/3.0 rad: durations
// −0.3/+0.5/+2.4 % against the straight legs in sum over 40 chains; no check: +8 %), so the
// straight legs are used instead.
constexpr double kLoopSlack = 2.0;  // rad
// A leg the law has not finished within kLegTimeBase + kLegTimeFactor × (its length at the
// aligned cruise speed) is a miss: a generous budget (the law swims about twice the cruise
// speed), which bounds the cost of a law that circles its waypoint.
constexpr double kLegTimeBase = 1.0;  // s
constexpr double kLegTimeFactor = 3.0;

// Target discs at the straight legs' corners round obstacles [m].
constexpr double kCornerRadius = 60e-6;
constexpr double kMinCornerRadius = 10e-6;
// A corner is also passed through its gate: the segment of kCornerGate from the corner outward,
// away from the obstacle it leads round (the corners of a grid path hug the obstacles, 35 µm off
// the wall example's discs: a law arriving there on a 370 µm arc cannot turn away in time). On
// the wall example gates of 150, 200, 300, 400 and 600 µm all gave the same guess.
constexpr double kCornerGate = 300e-6;
// At a corner the manoeuvre chosen is the best of the first kAheadTries (by score) after whose
// arrival a manoeuvre to the next target exists (on the wall example the best two arrive turning
// into the disc beyond; 1 or 3 tries leave the wall without a guess, 12 and 30 find the same).
// Not at waypoints: on the examples it changed no guess and cost the zigzag 30 % of its time.
constexpr int kAheadTries = 12;

// What a search aims at: a disc, and for a corner also a gate, the segment from the corner
// outward (length `gate`): passing the corner anywhere on its outer side does what the corner is
// for, leading round the obstacle.
struct Goal {
  Eigen::Vector2d centre;
  double radius = 0.0;
  Eigen::Vector2d outward = Eigen::Vector2d::Zero();  // unit
  double gate = 0.0;                                  // [m]; 0: the disc only

  // Distance from p to the disc's centre, or to the gate when that is nearer.
  [[nodiscard]] double Distance(const Eigen::Vector2d& p) const {
    const double d = (p - centre).norm();
    if (gate <= 0.0) return d;
    const double along = std::clamp((p - centre).dot(outward), 0.0, gate);
    return std::min(d, (p - centre - along * outward).norm());
  }
  // Reached by the step from a to b: b inside the disc, or the step crosses the gate.
  [[nodiscard]] bool Reached(const Eigen::Vector2d& a, const Eigen::Vector2d& b) const {
    if ((b - centre).norm() <= radius) return true;
    if (gate <= 0.0) return false;
    const Eigen::Vector2d across(-outward.y(), outward.x());
    const double sa = (a - centre).dot(across), sb = (b - centre).dot(across);
    if ((sa > 0.0) == (sb > 0.0) || sa == sb) return false;
    const double along = (a + (sa / (sa - sb)) * (b - a) - centre).dot(outward);
    return along >= 0.0 && along <= gate;
  }
};

class SteeringLaw {
 public:
  SteeringLaw(const model::Scenario& s, double step, double obstacle_margin, double chamber_margin)
      : scenario_(s),
        obstacle_margin_(obstacle_margin),
        chamber_margin_(chamber_margin),
        stepper_(OverdampedDynamics(s.cell)),
        e_max_(s.field.max_magnitude),
        e_min_(s.field.min_magnitude),
        // A hair under the limit, so rows a step apart in floating point stay within it.
        max_step_(s.field.max_rate ? (1.0 - 1e-6) * *s.field.max_rate * step
                                   : std::numeric_limits<double>::infinity()),
        step_(step) {
    turn_rate_ = std::abs(stepper_.dynamics().Rates(0.0, Target(0.0, 1))[2]);
  }

  // Inside the chamber (shrunk by chamber_margin) and clear of every obstacle (grown by
  // obstacle_margin)?
  [[nodiscard]] bool Clear(const Eigen::Vector2d& p) const { return Blocker(p) == kClear; }

  static constexpr int kClear = -1, kChamber = -2;
  // What p runs into: kClear, kChamber (outside the shrunk chamber) or an obstacle's index.
  [[nodiscard]] int Blocker(const Eigen::Vector2d& p) const {
    if (const auto& c = scenario_.chamber;
        c && !(p.x() >= c->x_min + chamber_margin_ && p.x() <= c->x_max - chamber_margin_ &&
               p.y() >= c->y_min + chamber_margin_ && p.y() <= c->y_max - chamber_margin_)) {
      return kChamber;
    }
    for (std::size_t j = 0; j < scenario_.obstacles.size(); ++j) {
      const model::Obstacle& o = scenario_.obstacles[j];
      if ((p - o.centre).norm() < o.radius + obstacle_margin_) return static_cast<int>(j);
    }
    return kClear;
  }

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

  struct Hit {
    double time = std::numeric_limits<double>::infinity();  // +inf: no hit
    double closest = std::numeric_limits<double>::infinity();
    double heading = 0.0;  // at the hit
  };
  // Holding `side`: when the goal is reached, and the closest approach.
  // Only hits before `limit` count (the search prunes with its best so far).
  [[nodiscard]] Hit HitTime(OverdampedDynamics::State x, FieldVector e, int side, const Goal& goal,
                            double limit = kPredictHorizon) const {
    Hit hit;
    const double heading = x[2];
    for (double t = step_; t <= std::min(limit, kPredictHorizon); t += step_) {
      const Eigen::Vector2d before = x.head<2>();
      Step(x, e, side);
      hit.closest = std::min(hit.closest, goal.Distance(x.head<2>()));
      if (goal.Reached(before, x.head<2>())) {
        hit.time = t;
        hit.heading = x[2];
        return hit;
      }
      if (std::abs(x[2] - heading) > kPredictTurn || !Clear(x.head<2>())) break;
    }
    return hit;
  }

  // The best two-arc manoeuvre to the goal (lowest score): hold `first` for `hold` s, then the
  // other side until the hit (hold = +inf: the hit comes while holding). `next`: the following
  // target, if any, for the arrival penalty. No hit: time = +inf. `all` (optional) gets every
  // manoeuvre that hits among those the pruning lets through (a branch is cut once it cannot
  // beat the best score so far, so a slower hit found after a faster one is not offered).
  struct Manoeuvre {
    int first = 1;
    double hold = 0.0;
    double time = std::numeric_limits<double>::infinity();
    double score = std::numeric_limits<double>::infinity();  // time + arrival penalty
  };
  [[nodiscard]] Manoeuvre Search(const OverdampedDynamics::State& x0, const FieldVector& e0,
                                 int side, const Goal& goal, const Eigen::Vector2d* next,
                                 std::vector<Manoeuvre>* all = nullptr) const {
    Manoeuvre best;
    // The time the next leg loses turning from the arrival heading toward its waypoint.
    const auto penalty = [&](double heading) {
      if (!next) return 0.0;
      const Eigen::Vector2d d = *next - goal.centre;
      return kArrivalWeight *
             std::abs(std::remainder(std::atan2(d.y(), d.x()) - heading, 2.0 * std::numbers::pi)) /
             turn_rate_;
    };
    const auto offer = [&](int first, double hold, double time, double heading) {
      const double score = time + penalty(heading);
      if (all && std::isfinite(time)) all->push_back({first, hold, time, score});
      if (score < best.score) best = {first, hold, time, score};
    };
    for (const int first : {-side, side}) {
      // Coarse: a branch every kHoldStepsPerBranch steps, each one's closest approach kept.
      std::array<double, kBranches> closest;
      closest.fill(std::numeric_limits<double>::infinity());
      OverdampedDynamics::State x = x0;
      FieldVector e = e0;
      int steps = 0;
      for (int i = 0; i < kBranches && steps * step_ < best.score; ++i) {
        const Hit branch = HitTime(x, e, -first, goal, best.score - steps * step_);
        closest[static_cast<std::size_t>(i)] = branch.closest;
        offer(first, steps * step_, steps * step_ + branch.time, branch.heading);
        bool hit = false, blocked = false;
        for (int k = 0; k < kHoldStepsPerBranch && !hit && !blocked; ++k) {
          const Eigen::Vector2d before = x.head<2>();
          Step(x, e, first);
          ++steps;
          hit = goal.Reached(before, x.head<2>());
          blocked = !Clear(x.head<2>());
        }
        if (blocked) break;
        if (hit) {
          offer(first, std::numeric_limits<double>::infinity(), steps * step_, x[2]);
          break;
        }
      }
      // Fine: every step round each local minimum of the closest approach that nearly hits
      // (a disc tens of µm wide falls easily between coarse branches).
      for (int i = 0; i < kBranches; ++i) {
        const auto c = [&](int j) {
          return j >= 0 && j < kBranches ? closest[static_cast<std::size_t>(j)]
                                         : std::numeric_limits<double>::infinity();
        };
        if (!(c(i) < kNearMiss) || c(i - 1) < c(i) || c(i + 1) < c(i)) continue;
        const int from = std::max(0, (i - 1) * kHoldStepsPerBranch);
        const int to = (i + 1) * kHoldStepsPerBranch;
        x = x0;
        e = e0;
        for (int k = 0; k < from; ++k)
          Step(x, e, first);
        for (int k = from; k <= to && k * step_ < best.score; ++k) {
          const Hit branch = HitTime(x, e, -first, goal, best.score - k * step_);
          offer(first, k * step_, k * step_ + branch.time, branch.heading);
          Step(x, e, first);
          if (!Clear(x.head<2>())) break;
        }
      }
    }
    return best;
  }

  // Search, looking one target ahead: of the first kAheadTries manoeuvres Search offers, by
  // score, the first after whose arrival Search finds a manoeuvre to `after` (the best one when
  // none has).
  [[nodiscard]] Manoeuvre SearchAhead(const OverdampedDynamics::State& x0, const FieldVector& e0,
                                      int side, const Goal& goal, const Eigen::Vector2d* next,
                                      const Goal& after) const {
    std::vector<Manoeuvre> all;
    const Manoeuvre best = Search(x0, e0, side, goal, next, &all);
    std::stable_sort(all.begin(), all.end(),
                     [](const Manoeuvre& a, const Manoeuvre& b) { return a.score < b.score; });
    for (std::size_t i = 0; i < all.size() && i < static_cast<std::size_t>(kAheadTries); ++i) {
      OverdampedDynamics::State x = x0;
      FieldVector e = e0;
      if (!Fly(x, e, all[i], goal)) continue;
      const int arrival_side = all[i].hold < all[i].time ? -all[i].first : all[i].first;
      if (std::isfinite(Search(x, e, arrival_side, after, nullptr).time)) return all[i];
    }
    return best;
  }

 private:
  // Flies m from (x, e) on the law's steps; true, with (x, e) at the arrival, when it reaches
  // the goal.
  bool Fly(OverdampedDynamics::State& x, FieldVector& e, const Manoeuvre& m,
           const Goal& goal) const {
    for (int n = 0; n * step_ <= m.time + 0.5 * step_; ++n) {
      const Eigen::Vector2d before = x.head<2>();
      Step(x, e, n * step_ < m.hold - 0.5 * step_ ? m.first : -m.first);
      if (goal.Reached(before, x.head<2>())) return true;
    }
    return false;
  }

  const model::Scenario& scenario_;
  double obstacle_margin_, chamber_margin_;
  model::OverdampedStepper stepper_;
  double e_max_, e_min_, max_step_, step_;
  double turn_rate_ = 1.0;  // rad/s on the arcs
};

}  // namespace

std::optional<model::FieldSchedule> SteeredSchedule(const model::Scenario& s,
                                                    double waypoint_margin, double obstacle_margin,
                                                    double chamber_margin, std::string* why) {
  const SteeringLaw law(s, kStep, obstacle_margin, chamber_margin);
  // Empty while the path keeps clear of the walls and the obstacles.
  const auto collision = [&](const Eigen::Vector2d& p, double t) -> std::string {
    const int blocker = law.Blocker(p);
    if (blocker == SteeringLaw::kClear) return {};
    std::ostringstream os;
    os.precision(3);
    if (blocker == SteeringLaw::kChamber) {
      os << "its path leaves the chamber at t = " << t << " s";
    } else {
      os << "its path enters obstacle " << blocker << " at t = " << t << " s";
    }
    return os.str();
  };
  const double cruise = model::TerminalSpeed(s.cell, 0.0, s.field.max_magnitude);
  const double time_limit = s.max_duration.value_or(std::numeric_limits<double>::infinity());
  OverdampedDynamics::State x{s.start.x, s.start.y, s.start.heading};
  std::vector<model::FieldSchedule::Row> rows;
  double t = 0.0;
  int side = 0;
  FieldVector e = FieldVector::Zero();
  // A leg the straight legs detour round obstacles is flown corner by corner: each corner a
  // target disc of up to kCornerRadius (less where an obstacle or a wall is nearer) and a gate
  // outward, on the outer side of the polyline's bend.
  const auto corner_radius = [&](const Eigen::Vector2d& c) {
    double room = kCornerRadius + obstacle_margin;
    for (const model::Obstacle& o : s.obstacles)
      room = std::min(room, (c - o.centre).norm() - o.radius);
    if (const auto& ch = s.chamber) {
      room = std::min(
          {room, c.x() - ch->x_min, ch->x_max - c.x(), c.y() - ch->y_min, ch->y_max - c.y()});
    }
    return std::max(room - obstacle_margin, kMinCornerRadius);
  };
  for (std::size_t k = 0; k < s.waypoints.size(); ++k) {
    const std::vector<Eigen::Vector2d> way =
        LegPolyline(s, x.head<2>(), s.waypoints[k].position, obstacle_margin);
    const double waypoint_radius = (1.0 - waypoint_margin) * s.waypoints[k].radius;
    const auto goal_at = [&](std::size_t j) {
      if (j + 1 == way.size()) return Goal{way[j], waypoint_radius};
      Goal g{way[j], corner_radius(way[j])};
      const Eigen::Vector2d in = (way[j] - way[j - 1]).normalized();
      const Eigen::Vector2d out = (way[j + 1] - way[j]).normalized();
      if ((in - out).norm() > 1e-3) {  // a bend, not a straight run through the corner
        g.outward = (in - out).normalized();
        g.gate = kCornerGate;
      }
      return g;
    };
    for (std::size_t j = 1; j < way.size(); ++j) {
      const bool corner = j + 1 < way.size();
      const Eigen::Vector2d target = way[j];
      const Goal goal = goal_at(j);
      const Eigen::Vector2d* next = corner                       ? &way[j + 1]
                                    : k + 1 < s.waypoints.size() ? &s.waypoints[k + 1].position
                                                                 : nullptr;
      const double leg_budget =
          kLegTimeBase + kLegTimeFactor * (target - x.head<2>()).norm() / cruise;
      const double leg_start = t;
      double heading_lo = x[2], heading_hi = x[2];
      const Eigen::Vector2d to_waypoint = target - x.head<2>();
      const double allowed_turn =
          std::abs(std::remainder(std::atan2(to_waypoint.y(), to_waypoint.x()) - x[2],
                                  2.0 * std::numbers::pi)) +
          kLoopSlack;
      // The manoeuvre in force (found by Search on the law's own steps, so it hits as predicted):
      // `first` until switch_at, then the other side until the hit. Without one, weave and search
      // again after kReplanAfter.
      bool planned = false;
      int first = 0;
      double switch_at = 0.0, until = 0.0, next_search = t;
      bool reached = (x.head<2>() - target).norm() <= goal.radius;
      while (!reached) {
        const Eigen::Vector2d d = target - x.head<2>();
        const double bearing_error =
            std::remainder(std::atan2(d.y(), d.x()) - x[2], 2.0 * std::numbers::pi);
        if (side == 0) {  // the first step: the field already on the waypoint's side
          side = bearing_error >= 0.0 ? 1 : -1;
          e = law.Target(x[2], side);
        }
        if (planned && t > until) planned = false;
        if (!planned && t >= next_search) {
          const SteeringLaw::Manoeuvre m =
              corner ? law.SearchAhead(x, e, side, goal, next, goal_at(j + 1))
                     : law.Search(x, e, side, goal, next);
          planned = std::isfinite(m.time);
          if (planned) {
            first = m.first;
            switch_at = t + m.hold;
            until = t + m.time + kCommitSlack;
          } else {
            next_search = t + kReplanAfter;
          }
        }
        if (planned) {
          side = t < switch_at - 0.5 * kStep ? first : -first;
        } else if (side * bearing_error < -kWeaveOvershoot) {
          side = -side;
        }
        rows.push_back({t, e});
        const Eigen::Vector2d before = x.head<2>();
        law.Step(x, e, side);
        reached = goal.Reached(before, x.head<2>());
        t += kStep;
        if (t - leg_start > leg_budget || t > time_limit || !x.allFinite()) {
          if (why) *why = "it misses waypoint " + std::to_string(k);
          return std::nullopt;
        }
        heading_lo = std::min(heading_lo, x[2]);
        heading_hi = std::max(heading_hi, x[2]);
        if (heading_hi - heading_lo > allowed_turn) {
          if (why) *why = "it loops on leg " + std::to_string(k);
          return std::nullopt;
        }
        if (std::string hit = collision(x.head<2>(), t); !hit.empty()) {
          if (why) *why = std::move(hit);
          return std::nullopt;
        }
      }
    }
  }
  // The field held a little past the last arrival, so a re-simulation on another integrator
  // still reaches the last disc within the schedule.
  rows.push_back({t, e});
  rows.push_back({t + 2.0 * kStep, e});
  return model::FieldSchedule(std::move(rows));
}

}  // namespace galvaplan::optimal_control::detail
