#include "initial_guess.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "galvaplan/model/analysis.hpp"
#include "galvaplan/model/integrators.hpp"

namespace galvaplan::optimal_control::detail {
namespace {

using model::FieldVector;
using model::OverdampedDynamics;

// A sampled path: times, states (SI) and fields (V/m).
struct Track {
  std::vector<double> t;
  std::vector<OverdampedDynamics::State> x;
  std::vector<FieldVector> e;
};

// Writes leg k of the guess from `track` (which starts at the leg's start), resampled at N+1
// evenly spaced times over [track.t.front(), track.t.back()].
void FillLeg(const Transcription& tr, int leg, const Track& track, Eigen::VectorXd& z) {
  const int n = tr.intervals_per_leg();
  const double t0 = track.t.front(), t1 = track.t.back();
  z[tr.DurationIndex(leg)] = std::max(t1 - t0, 1e-2);
  std::size_t k = 0;
  for (int j = 0; j <= n; ++j) {
    const double t = t0 + (t1 - t0) * j / n;
    while (k + 2 < track.t.size() && track.t[k + 1] < t)
      ++k;
    const double span = track.t[std::min(k + 1, track.t.size() - 1)] - track.t[k];
    const double s = span > 0.0 ? std::clamp((t - track.t[k]) / span, 0.0, 1.0) : 0.0;
    const std::size_t k1 = std::min(k + 1, track.t.size() - 1);
    const OverdampedDynamics::State x = track.x[k] + s * (track.x[k1] - track.x[k]);
    const FieldVector e = track.e[k] + s * (track.e[k1] - track.e[k]);
    const int node = leg * n + j;
    z[Transcription::Index(node, 0)] = x[0] / kMetresPerUnit;
    z[Transcription::Index(node, 1)] = x[1] / kMetresPerUnit;
    z[Transcription::Index(node, 2)] = x[2];
    z[Transcription::Index(node, 3)] = e.x() / kVoltsPerMetrePerUnit;
    z[Transcription::Index(node, 4)] = e.y() / kVoltsPerMetrePerUnit;
  }
}

constexpr double kGuessFieldOffset = 0.05;  // rad (3°)

double Cruise(const model::Scenario& s) {
  return model::TerminalSpeed(s.cell, 0.0, s.field.max_magnitude);
}

}  // namespace

Eigen::VectorXd StraightLegsGuess(const Transcription& t, const model::Scenario& s,
                                  double obstacle_margin) {
  Eigen::VectorXd z = Eigen::VectorXd::Zero(t.num_variables());
  Eigen::Vector2d from(s.start.x, s.start.y);
  for (int k = 0; k < t.legs(); ++k) {
    const Eigen::Vector2d to = s.waypoints[static_cast<std::size_t>(k)].position;
    // The leg as a polyline: straight, or around the first obstacle on it by the side the line
    // passes (its left side when the line goes through the centre, which gives the solver no
    // side to move to; the right side when the left corner is blocked and the right is not).
    std::vector<Eigen::Vector2d> corners = {from};
    for (const model::Obstacle& o : s.obstacles) {
      const Eigen::Vector2d d = to - from;
      const double len = d.norm();
      if (len == 0.0) continue;
      const double along = std::clamp((o.centre - from).dot(d) / (len * len), 0.0, 1.0);
      const double clearance = o.radius + obstacle_margin + 30e-6;
      if ((from + along * d - o.centre).norm() < clearance) {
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
        if (!clear(o.centre + 1.3 * clearance * normal) &&
            clear(o.centre - 1.3 * clearance * normal)) {
          normal = -normal;
        }
        corners.push_back(o.centre + 1.3 * clearance * normal);
        break;
      }
    }
    corners.push_back(to);
    Track track;
    double time = 0.0;
    for (std::size_t c = 0; c + 1 < corners.size(); ++c) {
      const Eigen::Vector2d d = corners[c + 1] - corners[c];
      const double heading = std::atan2(d.y(), d.x());
      // The field slightly off the leg (kGuessFieldOffset): exactly aligned with the heading, the
      // aligned path is a saddle of minimum time (weaving is faster) and Ipopt crawls off it.
      const double psi = heading + kGuessFieldOffset;
      const FieldVector e = s.field.max_magnitude * FieldVector(std::cos(psi), std::sin(psi));
      const double duration = std::max(d.norm() / Cruise(s), 0.05);
      track.t.push_back(time);
      track.x.push_back({corners[c].x(), corners[c].y(), heading});
      track.e.push_back(e);
      time += duration;
      track.t.push_back(time);
      track.x.push_back({corners[c + 1].x(), corners[c + 1].y(), heading});
      track.e.push_back(e);
    }
    FillLeg(t, k, track, z);
    from = to;
  }
  z[Transcription::Index(0, 2)] = s.start.heading;
  return z;
}

bool ScheduleGuess(const Transcription& t, const model::Scenario& s,
                   const model::FieldSchedule& schedule, Eigen::VectorXd& guess) {
  const OverdampedDynamics dyn(s.cell);
  model::SimulationOptions so;
  so.duration = std::max(schedule.Duration(), 1e-3);
  so.output_interval = 0.005;
  const auto r = model::AdaptiveIntegrator(dyn).Simulate({s.start.x, s.start.y, s.start.heading},
                                                         schedule, so);
  guess = Eigen::VectorXd::Zero(t.num_variables());
  std::size_t i = 0;
  for (int k = 0; k < t.legs(); ++k) {
    const model::Waypoint& w = s.waypoints[static_cast<std::size_t>(k)];
    Track track;
    bool reached = false;
    for (; i < r.times.size(); ++i) {
      track.t.push_back(r.times[i]);
      track.x.push_back(r.states[i]);
      track.e.push_back(schedule.FieldAt(r.times[i]));
      // Split where the schedule reaches the disc (its full radius: a solution of the shrunk
      // problem ends right on the shrunk edge, which a re-simulation may just miss).
      if ((r.states[i].head<2>() - w.position).norm() <= w.radius) {
        reached = true;
        break;
      }
    }
    if (!reached || track.t.size() < 2) return false;
    FillLeg(t, k, track, guess);
  }
  return true;
}

Eigen::VectorXd Refine(const Transcription& coarse, const Eigen::VectorXd& z,
                       const Transcription& fine) {
  Eigen::VectorXd out = Eigen::VectorXd::Zero(fine.num_variables());
  const int ratio = fine.intervals_per_leg() / coarse.intervals_per_leg();
  for (int k = 0; k < coarse.legs(); ++k)
    out[fine.DurationIndex(k)] = z[coarse.DurationIndex(k)];
  for (int j = 0; j < fine.nodes(); ++j) {
    const int a = j / ratio, rem = j % ratio;
    const int b = std::min(a + 1, coarse.nodes() - 1);
    const double s = static_cast<double>(rem) / ratio;
    for (int c = 0; c < 5; ++c) {
      out[Transcription::Index(j, c)] =
          (1 - s) * z[Transcription::Index(a, c)] + s * z[Transcription::Index(b, c)];
    }
  }
  return out;
}

}  // namespace galvaplan::optimal_control::detail
