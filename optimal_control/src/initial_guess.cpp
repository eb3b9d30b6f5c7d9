#include "initial_guess.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <vector>

#include "galvaplan/model/analysis.hpp"
#include "galvaplan/model/integrators.hpp"
#include "galvaplan/model/verification.hpp"
#include "guess_path.hpp"

namespace galvaplan::optimal_control::detail {
namespace {

using model::FieldVector;
using model::OverdampedDynamics;

// A sampled path: times, states (SI) and fields (V/m): the field the cell acts on and, with a
// planned lag, the applied one (empty without: the same).
struct Track {
  std::vector<double> t;
  std::vector<OverdampedDynamics::State> x;
  std::vector<FieldVector> e;
  std::vector<FieldVector> a;
};

// Writes leg k of the guess from `track` (which starts at the leg's start), resampled at the
// leg's node times over [track.t.front(), track.t.back()].
void FillLeg(const Transcription& tr, int leg, const Track& track, Eigen::VectorXd& z) {
  const double t0 = track.t.front(), t1 = track.t.back();
  z[tr.DurationIndex(leg)] = std::max(t1 - t0, 1e-2);
  std::size_t k = 0;
  const int n = tr.UniformIntervals(leg);
  for (int node = tr.LegFirstNode(leg); node <= tr.LegEndNode(leg); ++node) {
    const int j = node - tr.LegFirstNode(leg);
    const double t = n > 0 ? t0 + (t1 - t0) * j / n : t0 + (t1 - t0) * tr.NodePosition(leg, node);
    while (k + 2 < track.t.size() && track.t[k + 1] < t)
      ++k;
    const double span = track.t[std::min(k + 1, track.t.size() - 1)] - track.t[k];
    const double s = span > 0.0 ? std::clamp((t - track.t[k]) / span, 0.0, 1.0) : 0.0;
    const std::size_t k1 = std::min(k + 1, track.t.size() - 1);
    const OverdampedDynamics::State x = track.x[k] + s * (track.x[k1] - track.x[k]);
    const FieldVector e = track.e[k] + s * (track.e[k1] - track.e[k]);
    z[Transcription::Index(node, 0)] = x[0] / kMetresPerUnit;
    z[Transcription::Index(node, 1)] = x[1] / kMetresPerUnit;
    z[Transcription::Index(node, 2)] = x[2];
    z[Transcription::Index(node, 3)] = e.x() / kVoltsPerMetrePerUnit;
    z[Transcription::Index(node, 4)] = e.y() / kVoltsPerMetrePerUnit;
    if (tr.lagged() && !track.a.empty()) {
      const FieldVector a = track.a[k] + s * (track.a[k1] - track.a[k]);
      z[tr.AppliedIndex(node, 0)] = a.x() / kVoltsPerMetrePerUnit;
      z[tr.AppliedIndex(node, 1)] = a.y() / kVoltsPerMetrePerUnit;
    }
  }
}

constexpr double kGuessFieldOffset = 0.05;  // rad (3°)
// Distance the guess keeps from an obstacle beyond its radius and obstacle_margin [m].
constexpr double kGuessClearance = 30e-6;
// A waypoint more than 135° off the heading is nearly behind the cell: a straight guess points
// the cell backwards, left and right turns are then almost symmetric, and Ipopt spends its
// iterations choosing one (the U-turn: 111 iterations). Such a leg starts with the tightest turn.
constexpr double kTurnFirstBearing = 0.75 * std::numbers::pi;
// The first leg turns first from 60° on: there the heading is the scenario's, fixed, and a
// straight guess turns it at the pinned start node in one jump. On random three-waypoint chains
// whose first leg lies up to 115° off the start heading, from the default guess (where the
// steered one gives way; measured when chosen): 13, 2, 13 and 3 % fewer
// iterations on four sets, one failure fewer, Σ durations −0.1…+0.2 %; 30°–60° measured alike.
// At later waypoints the node is free, and a 60° threshold there was measured worse (the zigzag
// from the straight legs: 62 → 188 iterations). A first waypoint inside the tightest circle on
// its side, which no turn toward it reaches, is reached by turning away first and then toward it
// (model::AwayThenToward; straight at it, Ipopt stopped at its iteration limit on such chains,
// and going round the other way is a loop that put one chain of 60 on a 51 % slower optimum).
constexpr double kTurnFirstBearingAtStart = std::numbers::pi / 3.0;

// The straight segments' field, as a fraction of E_max. At E_max itself every node sits on the
// bound |E|² ≤ E_max²: Ipopt pushes the slack inside (bound_push: 0.25 (V/cm)² at 5 V/cm, the
// inf_pr of 0.245 at the channel's iteration 0) and spends its first barrier problem pulling the
// field off the bound. Measured from the default guess when chosen, fractions 1.0, 0.9, 0.85,
// 0.8, 0.75, 0.7, 0.6 on four sets of random chains (seeds 1–40, 41–100, 1001–1060, the 40
// obstacle scenarios): 17,515, 16,752, 16,222, 15,998, 16,280, 17,354, 17,725 iterations; 0.8
// on two fresh sets (101–160, 2001–2060): −10 % iterations against E_max, Σ durations
// −0.2/−0.7 %, the same verified count. Turns (AppendArc) stay at E_max: the tightest turn's
// radius does not depend on |E|, and arcs at 0.8 E_max were measured worse (17,237).
constexpr double kGuessFieldFraction = 0.8;

// The straight segments' |E|: kGuessFieldFraction · E_max, or midway between the bounds when
// E_min is above that (inside both bounds unless they coincide).
double GuessMagnitude(const model::Scenario& s) {
  const double e = kGuessFieldFraction * s.field.max_magnitude;
  return e > s.field.min_magnitude ? e : 0.5 * (s.field.min_magnitude + s.field.max_magnitude);
}

// The speed of the straight segments: aligned, at the guess's field.
double Cruise(const model::Scenario& s) {
  return model::TerminalSpeed(s.cell, 0.0, GuessMagnitude(s));
}

// The field at GuessMagnitude slightly off the heading (kGuessFieldOffset): exactly
// aligned, the aligned path is a saddle of minimum time (weaving is faster) and Ipopt crawls off
// it.
FieldVector AlongHeading(const model::Scenario& s, double heading) {
  const double psi = heading + kGuessFieldOffset;
  return GuessMagnitude(s) * FieldVector(std::cos(psi), std::sin(psi));
}

// Appends to `track` an arc of the tightest turn from its last point, heading `heading`: `sign`
// +1 left, −1 right, by `angle` ≥ 0, the field held at the turn's angle from the heading, in
// pieces of ≤ 0.2 rad (none for angle 0). Updates `heading` (unwrapped).
void AppendArc(const model::Scenario& s, const model::TightestTurn& turn, double sign, double angle,
               Track& track, double& heading) {
  const double r = turn.radius;
  const Eigen::Vector2d left(-std::sin(heading), std::cos(heading));
  const Eigen::Vector2d centre = track.x.back().head<2>() + sign * r * left;
  double time = track.t.back();
  const int pieces = static_cast<int>(std::ceil(angle / 0.2));
  for (int i = 1; i <= pieces; ++i) {
    const double h = heading + sign * angle * i / pieces;
    const Eigen::Vector2d radial = -sign * r * Eigen::Vector2d(-std::sin(h), std::cos(h));
    time += r * angle / pieces / turn.speed;
    const double psi = h + sign * turn.field_angle;
    track.t.push_back(time);
    track.x.push_back({centre.x() + radial.x(), centre.y() + radial.y(), h});
    track.e.push_back(s.field.max_magnitude * FieldVector(std::cos(psi), std::sin(psi)));
  }
  heading += sign * angle;
}

// Appends to `track` the way from its last point, heading `heading`, to `to`: when `to` is more
// than kTurnFirstBearing off the heading (at the start, more than kTurnFirstBearingAtStart and
// outside the tightest circle on its side), the tightest turn toward `to`, left or right,
// whichever is shorter, then straight at cruise speed; at the start, when `to` is inside the
// circle on its side (and within kTurnFirstBearing), the tightest turn away from it and then
// toward it onto it; otherwise straight. When `to` is inside both turning circles, straight.
// Updates `heading` (unwrapped) to the arrival heading.
void AppendTurnThenStraight(const model::Scenario& s, const model::TightestTurn& turn,
                            const Eigen::Vector2d& to, bool direct, bool round_inside, int* rounded,
                            bool at_start, Track& track, double& heading) {
  const Eigen::Vector2d p = track.x.back().head<2>();
  const Eigen::Vector2d d = to - p;
  const Eigen::Vector2d forward(std::cos(heading), std::sin(heading));
  const Eigen::Vector2d left(-forward.y(), forward.x());
  const double x = d.dot(forward), y = d.dot(left);
  double left_angle = 0.0, right_angle = 0.0;
  const double r = turn.radius;
  const double via_left = model::TurnThenStraight(x, y, r, &left_angle);
  const double via_right = model::TurnThenStraight(x, -y, r, &right_angle);
  double time = track.t.back();
  // Inside the tightest turning circle on its own side the waypoint cannot be reached by turning
  // toward it. With `round_inside` such a leg goes round the other side (see StraightLegsGuess).
  const bool inside_own_circle = !std::isfinite(y >= 0.0 ? via_left : via_right);
  const bool round =
      round_inside && direct && inside_own_circle && std::isfinite(y >= 0.0 ? via_right : via_left);
  if (round) ++*rounded;
  const double bearing = std::abs(std::atan2(y, x));
  const bool behind = round || bearing > kTurnFirstBearing ||
                      (at_start && bearing > kTurnFirstBearingAtStart && !inside_own_circle);
  double away = 0.0, toward = 0.0;
  const double own = y >= 0.0 ? 1.0 : -1.0;  // the side `to` is on
  if (at_start && direct && inside_own_circle && !behind &&
      std::isfinite(model::AwayThenToward(x, own * y, r, &away, &toward))) {
    AppendArc(s, turn, -own, away, track, heading);
    AppendArc(s, turn, own, toward, track, heading);
    track.x.back().head<2>() = to;  // on it up to rounding
    return;
  }
  if (behind && (std::isfinite(via_left) || std::isfinite(via_right))) {
    const double sign = via_left <= via_right ? 1.0 : -1.0;
    AppendArc(s, turn, sign, sign > 0 ? left_angle : right_angle, track, heading);
    time = track.t.back();
  } else {
    // The heading and field jump to the segment's at its start (at a leg's first point, in
    // place; at a corner, a second point at the same time).
    // The direction of the segment on the branch nearest the current (unwrapped) heading.
    const double direction = std::atan2(d.y(), d.x());
    heading = std::abs(direction - heading) <= std::numbers::pi
                  ? direction
                  : heading + std::remainder(direction - heading, 2.0 * std::numbers::pi);
    if (track.t.size() > 1) {
      track.t.push_back(time);
      track.x.push_back(track.x.back());
      track.e.push_back(track.e.back());
    }
    track.x.back()[2] = heading;
    track.e.back() = AlongHeading(s, heading);
  }
  const Eigen::Vector2d q = track.x.back().head<2>();
  time += std::max((to - q).norm() / Cruise(s), 0.05);
  track.t.push_back(time);
  track.x.push_back({to.x(), to.y(), heading});
  track.e.push_back(AlongHeading(s, heading));
}

}  // namespace

std::vector<Eigen::Vector2d> LegPolyline(const model::Scenario& s, const Eigen::Vector2d& from,
                                         const Eigen::Vector2d& to, double obstacle_margin,
                                         int asked_side) {
  // The leg as a polyline: straight when clear; else round the first obstacle on it by one
  // corner, on the side the line passes (its left side when the line goes through the
  // centre, which gives the solver no side to move to; the right side when the left corner is
  // blocked and the right is not); else, when that corner's way is blocked too (a wall, a
  // cluster), a shortest way on a grid pulled taut (guess_path.hpp).
  std::vector<Eigen::Vector2d> corners = {from};
  const double clearance = obstacle_margin + kGuessClearance;
  for (const model::Obstacle& o : s.obstacles) {
    const Eigen::Vector2d d = to - from;
    const double len = d.norm();
    if (len == 0.0) continue;
    const double along = std::clamp((o.centre - from).dot(d) / (len * len), 0.0, 1.0);
    const double reach = o.radius + clearance;
    if ((from + along * d - o.centre).norm() < reach) {
      Eigen::Vector2d normal(-d.y() / len, d.x() / len);
      const Eigen::Vector2d side = from + along * d - o.centre;
      if (side.norm() > 1e-9 && normal.dot(side) < 0.0) normal = -normal;
      // Go round the other side when this side's corner is inside another obstacle or
      // outside the chamber and the other's is not.
      auto clear = [&](const Eigen::Vector2d& p) {
        if (s.chamber && !s.chamber->Contains(p)) return false;
        for (const model::Obstacle& q : s.obstacles) {
          if ((p - q.centre).norm() < q.radius + obstacle_margin) return false;
        }
        return true;
      };
      if (!clear(o.centre + 1.3 * reach * normal) && clear(o.centre - 1.3 * reach * normal)) {
        normal = -normal;
      }
      // The side asked for (left of the leg: +1, right: −1), when its corner is clear.
      if (asked_side != 0) {
        Eigen::Vector2d asked(-d.y() / len, d.x() / len);
        if (asked_side < 0) asked = -asked;
        if (clear(o.centre + 1.3 * reach * asked)) normal = asked;
      }
      const Eigen::Vector2d corner = o.centre + 1.3 * reach * normal;
      if (!(SegmentClear(s, from, corner, clearance) && SegmentClear(s, corner, to, clearance))) {
        if (auto way = GridPolyline(s, from, to, clearance)) {
          corners.assign(way->begin(), way->end() - 1);
          break;
        }
      }
      corners.push_back(corner);
      break;
    }
  }
  corners.push_back(to);
  return corners;
}

namespace {

// Straight legs from leg `first` on, starting at `from` with `heading` (StraightLegsGuess).
void FillStraightLegs(const Transcription& t, const model::Scenario& s, int first,
                      Eigen::Vector2d from, double heading, double obstacle_margin,
                      bool round_inside, int* rounded, Eigen::VectorXd& z, int first_leg_side = 0) {
  const model::TightestTurn turn = model::TightestLeftTurn(s.cell, s.field.max_magnitude);
  for (int k = first; k < t.legs(); ++k) {
    const Eigen::Vector2d to = s.waypoints[static_cast<std::size_t>(k)].position;
    std::vector<Eigen::Vector2d> corners =
        LegPolyline(s, from, to, obstacle_margin, k == first ? first_leg_side : 0);
    Track track;
    track.t.push_back(0.0);
    track.x.push_back({from.x(), from.y(), heading});
    track.e.push_back(AlongHeading(s, heading));
    for (std::size_t c = 1; c < corners.size(); ++c) {
      AppendTurnThenStraight(s, turn, corners[c], corners.size() == 2, round_inside, rounded,
                             k == 0 && c == 1, track, heading);
    }
    FillLeg(t, k, track, z);
    from = to;
  }
}

// The overdamped path of `schedule` from the scenario's start (on its swaying model when it plans
// for a sway), split at each waypoint's disc in
// turn: fills the legs it reaches and returns how many.
int FillScheduleLegs(const Transcription& t, const model::Scenario& s,
                     const model::FieldSchedule& schedule, Eigen::VectorXd& guess,
                     OverdampedDynamics::State* end, double capture = 0.0) {
  const OverdampedDynamics dyn(s.cell);
  model::SimulationOptions so;
  so.duration = std::max(schedule.Duration(), 1e-3);
  so.output_interval = 0.005;
  // On the scenario's model: with a planned sway, the cilia act at the swayed axis.
  const model::SwayPath sway = model::PlannedSwayPath(s, 0.0, so.duration);
  // With a planned lag, under the field the cell acts on (the schedule is the applied one).
  const std::optional<model::FieldSchedule> acting =
      t.lagged() ? std::optional<model::FieldSchedule>(model::ActingFieldSchedule(
                       schedule, s.planned_response_lag, s.StartActingField(), 1e-3, so.duration))
                 : std::nullopt;
  const model::FieldSchedule& played = acting ? *acting : schedule;
  const auto r = model::AdaptiveIntegrator(dyn).Simulate(
      {s.start.x, s.start.y, s.start.heading}, played, so, s.planned_sway ? &sway : nullptr);
  std::size_t i = 0;
  int filled = 0;
  for (int k = 0; k < t.legs(); ++k) {
    const model::Waypoint& w = s.waypoints[static_cast<std::size_t>(k)];
    Track track;
    bool reached = false;
    const std::size_t leg_start = i;
    std::size_t nearest = i;
    double nearest_distance = std::numeric_limits<double>::infinity();
    for (; i < r.times.size(); ++i) {
      track.t.push_back(r.times[i]);
      track.x.push_back(r.states[i]);
      track.e.push_back(played.FieldAt(r.times[i]));
      if (acting) track.a.push_back(schedule.FieldAt(r.times[i]));
      // Split where the schedule reaches the disc (its full radius: a solution of the shrunk
      // problem ends right on the shrunk edge, which a re-simulation may just miss).
      const double d = (r.states[i].head<2>() - w.position).norm();
      if (d <= w.radius) {
        reached = true;
        break;
      }
      if (d < nearest_distance) nearest_distance = d, nearest = i;
    }
    // A schedule that passes the disc by within `capture` of its edge: the leg ends at its
    // closest approach, and the solve closes the gap.
    if (!reached && capture > 0.0 && nearest_distance <= w.radius + capture) {
      const std::size_t keep = nearest - leg_start + 1;
      track.t.resize(keep);
      track.x.resize(keep);
      track.e.resize(keep);
      if (acting) track.a.resize(keep);
      i = nearest;
      reached = true;
    }
    if (!reached || track.t.size() < 2) break;
    FillLeg(t, k, track, guess);
    if (end) *end = track.x.back();
    ++filled;
  }
  return filled;
}

}  // namespace

Eigen::VectorXd StraightLegsGuess(const Transcription& t, const model::Scenario& s,
                                  double obstacle_margin, bool round_inside, int* legs_rounded,
                                  int first_leg_side) {
  int rounded = 0;
  Eigen::VectorXd z = Eigen::VectorXd::Zero(t.num_variables());
  // The heading is unwrapped: φ is a real variable of the NLP.
  FillStraightLegs(t, s, 0, Eigen::Vector2d(s.start.x, s.start.y), s.start.heading, obstacle_margin,
                   round_inside, &rounded, z, first_leg_side);
  z[Transcription::Index(0, 2)] = s.start.heading;
  if (legs_rounded) *legs_rounded = rounded;
  return z;
}

int FirstLegSide(const Transcription& t, const model::Scenario& s, const Eigen::VectorXd& guess,
                 double obstacle_margin) {
  if (s.waypoints.empty() || t.legs() < 1) return 0;
  const Eigen::Vector2d from(s.start.x, s.start.y);
  const Eigen::Vector2d to = s.waypoints.front().position;
  const std::vector<Eigen::Vector2d> left = LegPolyline(s, from, to, obstacle_margin, 1);
  const std::vector<Eigen::Vector2d> right = LegPolyline(s, from, to, obstacle_margin, -1);
  if (left == right || left.size() != 3 || right.size() != 3) return 0;  // no choice of side
  // The obstacle both go round: midway between their corners.
  const Eigen::Vector2d centre = 0.5 * (left[1] + right[1]);
  const Eigen::Vector2d d = to - from;
  // The guess's node nearest that obstacle, on the first leg.
  double nearest = std::numeric_limits<double>::infinity();
  int side = 0;
  for (int j = t.LegFirstNode(0); j <= t.LegEndNode(0); ++j) {
    const Eigen::Vector2d p(guess[Transcription::Index(j, 0)], guess[Transcription::Index(j, 1)]);
    const Eigen::Vector2d q = p * kMetresPerUnit - centre;
    if (q.norm() < nearest) {
      nearest = q.norm();
      side = d.x() * q.y() - d.y() * q.x() >= 0.0 ? 1 : -1;
    }
  }
  return side;
}

int ContinuationGuess(const Transcription& t, const model::Scenario& s,
                      const model::FieldSchedule& schedule, double obstacle_margin,
                      Eigen::VectorXd& guess, double capture) {
  guess = Eigen::VectorXd::Zero(t.num_variables());
  OverdampedDynamics::State end;
  const int filled = FillScheduleLegs(t, s, schedule, guess, &end, capture);
  if (filled == 0) return 0;
  int rounded = 0;
  FillStraightLegs(t, s, filled, end.head<2>(), end[2], obstacle_margin, false, &rounded, guess);
  return filled;
}

bool ScheduleGuess(const Transcription& t, const model::Scenario& s,
                   const model::FieldSchedule& schedule, Eigen::VectorXd& guess) {
  guess = Eigen::VectorXd::Zero(t.num_variables());
  return FillScheduleLegs(t, s, schedule, guess, nullptr) == t.legs();
}

model::FieldSchedule RampFrom(const model::FieldSchedule& schedule, const model::FieldVector& start,
                              double rate) {
  if (schedule.empty() || !(rate > 0.0)) return schedule;
  const double ramp = (schedule.FieldAt(0.0) - start).norm() / rate;
  if (!(ramp > 0.0)) return schedule;
  std::vector<model::FieldSchedule::Row> rows;
  rows.reserve(schedule.rows().size() + 16);
  constexpr int kRampRows = 16;
  for (int k = 0; k <= kRampRows; ++k) {
    const double t = ramp * k / kRampRows;
    rows.push_back({t, start + (schedule.FieldAt(t) - start) * (t / ramp)});
  }
  for (const model::FieldSchedule::Row& row : schedule.rows()) {
    if (row.time > ramp) rows.push_back(row);
  }
  return model::FieldSchedule(std::move(rows));
}

void PinStartField(const Transcription& t, const model::Scenario& s, Eigen::VectorXd& guess) {
  if (t.lagged()) {  // node 0's (ex, ey) is the acting field; its applied field is FieldIndex's
    const Eigen::Vector2d acting = s.StartActingField() / kVoltsPerMetrePerUnit;
    guess[Transcription::Index(0, 3)] = acting.x();
    guess[Transcription::Index(0, 4)] = acting.y();
  }
  if (!s.start_field) return;
  guess[t.FieldIndex(0, 0)] = s.start_field->x() / kVoltsPerMetrePerUnit;
  guess[t.FieldIndex(0, 1)] = s.start_field->y() / kVoltsPerMetrePerUnit;
}

Eigen::VectorXd Refine(const Transcription& coarse, const Eigen::VectorXd& z,
                       const Transcription& fine) {
  Eigen::VectorXd out = Eigen::VectorXd::Zero(fine.num_variables());
  auto set = [&](int j, int a, double s) {
    const int b = std::min(a + 1, coarse.nodes() - 1);
    for (int c = 0; c < 5; ++c) {
      out[Transcription::Index(j, c)] =
          (1 - s) * z[Transcription::Index(a, c)] + s * z[Transcription::Index(b, c)];
    }
    if (coarse.lagged() && fine.lagged()) {
      for (int c = 0; c < 2; ++c) {
        out[fine.AppliedIndex(j, c)] =
            (1 - s) * z[coarse.AppliedIndex(a, c)] + s * z[coarse.AppliedIndex(b, c)];
      }
    }
  };
  for (int k = 0; k < coarse.legs(); ++k) {
    out[fine.DurationIndex(k)] = z[coarse.DurationIndex(k)];
    const int nc = coarse.UniformIntervals(k), nf = fine.UniformIntervals(k);
    const int first_c = coarse.LegFirstNode(k), first_f = fine.LegFirstNode(k);
    if (nc > 0 && nf > 0) {  // uniform to uniform: exact positions
      for (int j = 0; j <= nf; ++j)
        set(first_f + j, first_c + j * nc / nf, static_cast<double>(j * nc % nf) / nf);
      continue;
    }
    // Otherwise locate each fine node in the coarse mesh by its position in the leg.
    int a = first_c;
    for (int j = first_f; j <= fine.LegEndNode(k); ++j) {
      const double at = fine.NodePosition(k, j);
      while (a + 1 < coarse.LegEndNode(k) && coarse.NodePosition(k, a + 1) <= at)
        ++a;
      const double lo = coarse.NodePosition(k, a), hi = coarse.NodePosition(k, a + 1);
      set(j, a, std::clamp((at - lo) / (hi - lo), 0.0, 1.0));
    }
  }
  return out;
}

}  // namespace galvaplan::optimal_control::detail
