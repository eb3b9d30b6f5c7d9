// The time loop shared by the integrators (private): stepping onto breakpoints, outputs, and
// event location by re-stepping. A Stepper provides
//   using State;
//   static constexpr bool kAdaptive;
//   double max_step() const, initial_step() const;
//   void Advance(double t, const State& y, double h, State& out);            // one plain step
// and, when kAdaptive:
//   long max_steps() const;
//   bool TryStep(double t, const State& y, double h, State& out, double& h_next);
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "galvaplan/model/field_schedule.hpp"
#include "galvaplan/model/integrators.hpp"
#include "galvaplan/model/simulation.hpp"

namespace galvaplan::model::detail {

// The angle the cilia act at: the heading itself, or the swayed axis of Sec. 3.5.
struct NoSway {
  double operator()(double, double heading) const { return heading; }
};
struct WithSway {
  const SwayPath* sway;
  double operator()(double t, double heading) const { return sway->AxisAngle(t, heading); }
};

// Breakpoints closer than this are one (absorbs k·Δ rounding against schedule row times).
inline double SnapTolerance(double t) {
  return 1e-12 * std::max(1.0, std::abs(t));
}

// Value of an event function; an occurrence is a change from > 0 to <= 0 (kWithinRadius), or
// any sign change (kHeadingCrossing).
inline double EventValue(const SimulationEvent& e, const Pose& p) {
  if (e.kind == SimulationEvent::Kind::kHeadingCrossing) return p.heading - e.heading;
  return std::hypot(p.x - e.point.x(), p.y - e.point.y()) - e.radius;
}

inline bool Occurs(const SimulationEvent& e, double g0, double g1) {
  if (e.kind == SimulationEvent::Kind::kHeadingCrossing) {
    return (g0 > 0.0 && g1 <= 0.0) || (g0 < 0.0 && g1 >= 0.0);
  }
  return g0 > 0.0 && g1 <= 0.0;
}

template <typename Stepper>
class SimulationDriver {
 public:
  using State = typename Stepper::State;

  SimulationDriver(Stepper& stepper, const FieldSchedule& schedule, const SimulationOptions& opt)
      : stepper_(stepper), schedule_breaks_(schedule.Breakpoints()), opt_(opt) {}

  SimulationResult<State> Run(const State& initial) {
    opt_.Validate();
    SimulationResult<State> r;
    const double end = opt_.duration;
    if (opt_.output_interval > 0.0) {
      const double n = std::floor(end / opt_.output_interval) + 2.0;
      if (n > 5e7) throw std::invalid_argument("output_interval gives more than 5e7 samples");
      r.times.reserve(static_cast<std::size_t>(n));
      r.states.reserve(static_cast<std::size_t>(n));
    } else {
      r.times.reserve(2);
      r.states.reserve(2);
    }
    r.times.push_back(0.0);
    r.states.push_back(initial);

    double t = 0.0;
    State y = initial;
    // Events already true at the start.
    for (std::size_t i = 0; i < opt_.events.size(); ++i) {
      const double g = EventValue(opt_.events[i], PoseOf(y));
      const bool at_start =
          opt_.events[i].kind == SimulationEvent::Kind::kHeadingCrossing ? g == 0.0 : g <= 0.0;
      if (at_start) {
        r.events.push_back({i, 0.0, PoseOf(y)});
        if (opt_.events[i].terminal) return Finish(r, 0.0, y, true);
      }
    }

    std::size_t next_schedule = 0, next_output = 1;
    double h_suggest = std::min(stepper_.initial_step(), end);
    State y_new = y;
    while (end - t > SnapTolerance(end)) {
      // The next breakpoint: a schedule row time, an output time or the end.
      while (next_schedule < schedule_breaks_.size() &&
             schedule_breaks_[next_schedule] <= t + SnapTolerance(t))
        ++next_schedule;
      double target = end;
      if (next_schedule < schedule_breaks_.size())
        target = std::min(target, schedule_breaks_[next_schedule]);
      bool is_output = false;
      if (opt_.output_interval > 0.0) {
        while (static_cast<double>(next_output) * opt_.output_interval <= t + SnapTolerance(t))
          ++next_output;
        const double out_t = static_cast<double>(next_output) * opt_.output_interval;
        if (out_t <= target + SnapTolerance(target)) {
          is_output = std::abs(out_t - target) <= SnapTolerance(target) || out_t < target;
          target = std::min(target, out_t);
        }
      }
      if (std::abs(target - end) <= SnapTolerance(end)) target = end;

      // Steps from t to target.
      while (target - t > SnapTolerance(target)) {
        double h;
        bool lands = false;
        if constexpr (Stepper::kAdaptive) {
          h = std::min(h_suggest, stepper_.max_step());
          if (t + h >= target - SnapTolerance(target)) {
            h = target - t;
            lands = true;
          }
          double h_next = h;
          if (!stepper_.TryStep(t, y, h, y_new, h_next)) {
            ++r.rejected_steps;
            h_suggest = h_next;
            if (h_suggest < 1e-14 * std::max(1.0, t)) {
              throw std::runtime_error("step size underflow at t = " + std::to_string(t) + " s");
            }
            CheckBudget(r);
            continue;
          }
          // A step shortened to land on a breakpoint does not shrink the suggestion.
          h_suggest = lands ? std::max(h_suggest, h_next) : h_next;
        } else {
          const double remaining = target - t;
          const double n = std::ceil(remaining / stepper_.max_step() - 1e-9);
          h = remaining / std::max(1.0, n);
          lands = n <= 1.0;
          stepper_.Advance(t, y, h, y_new);
        }
        ++r.steps;
        CheckBudget(r);
        const double t_new = lands ? target : t + h;
        if (LocateEvents(r, t, y, t_new - t, y_new)) return r;
        t = t_new;
        y = y_new;
      }
      t = target;
      if (is_output && !(r.times.back() == t)) {
        r.times.push_back(t);
        r.states.push_back(y);
      }
    }
    return Finish(r, end, y, false);
  }

 private:
  void CheckBudget(const SimulationResult<State>& r) const {
    if constexpr (Stepper::kAdaptive) {
      if (r.steps + r.rejected_steps > stepper_.max_steps()) {
        throw std::runtime_error("more than " + std::to_string(stepper_.max_steps()) +
                                 " steps; the problem is too stiff for the tolerances");
      }
    }
  }

  SimulationResult<State>& Finish(SimulationResult<State>& r, double t, const State& y,
                                  bool by_event) {
    r.final_time = t;
    r.final_state = y;
    r.stopped_by_event = by_event;
    if (!(r.times.back() == t)) {
      r.times.push_back(t);
      r.states.push_back(y);
    }
    return r;
  }

  // State at t0 + theta from (t0, y0) by one plain step.
  State At(double t0, const State& y0, double theta, SimulationResult<State>& r) {
    State out = y0;
    if (theta > 0.0) {
      stepper_.Advance(t0, y0, theta, out);
      ++r.event_steps;
    }
    return out;
  }

  // Illinois regula falsi for the first θ in (a, b] where event e occurs; g(a) = ga, g(b) = gb.
  double Refine(const SimulationEvent& e, double t0, const State& y0, double a, double ga, double b,
                double gb, SimulationResult<State>& r, State& y_at) {
    int side = 0;
    for (int iter = 0; iter < 100 && b - a > opt_.event_time_tolerance; ++iter) {
      double m = (ga * b - gb * a) / (ga - gb);
      if (!(m > a && m < b)) m = 0.5 * (a + b);
      const State ym = At(t0, y0, m, r);
      const double gm = EventValue(e, PoseOf(ym));
      if (Occurs(e, ga, gm)) {  // crossing in (a, m]
        b = m;
        gb = gm;
        if (side == -1) ga *= 0.5;
        side = -1;
      } else {
        a = m;
        ga = gm;
        if (side == 1) gb *= 0.5;
        side = 1;
      }
    }
    y_at = At(t0, y0, b, r);
    return b;
  }

  // Finds occurrences in the step (t0, y0) → (t0 + h, y1). Returns true when a terminal event
  // ended the simulation (r is then finished).
  bool LocateEvents(SimulationResult<State>& r, double t0, const State& y0, double h,
                    const State& y1) {
    if (opt_.events.empty()) return false;
    const Pose p0 = PoseOf(y0), p1 = PoseOf(y1);
    struct Found {
      std::size_t index;
      double theta;
      State state;
    };
    Found found[32];
    std::size_t nfound = 0;
    for (std::size_t i = 0; i < opt_.events.size(); ++i) {
      const SimulationEvent& e = opt_.events[i];
      const double g0 = EventValue(e, p0);
      double g1 = EventValue(e, p1);
      double b = h;
      if (!Occurs(e, g0, g1) && e.kind == SimulationEvent::Kind::kWithinRadius && g0 > 0.0) {
        // Both ends outside: does the chord pass within the radius? Probe its closest point.
        const double dx = p1.x - p0.x, dy = p1.y - p0.y;
        const double len2 = dx * dx + dy * dy;
        if (len2 > 0.0) {
          const double s = ((e.point.x() - p0.x) * dx + (e.point.y() - p0.y) * dy) / len2;
          if (s > 0.0 && s < 1.0 &&
              std::hypot(p0.x + s * dx - e.point.x(), p0.y + s * dy - e.point.y()) < e.radius) {
            const State ys = At(t0, y0, s * h, r);
            const double gs = EventValue(e, PoseOf(ys));
            if (gs <= 0.0) {
              b = s * h;
              g1 = gs;
            }
          }
        }
      }
      if (!Occurs(e, g0, g1)) continue;
      State y_at = y1;
      const double theta = Refine(e, t0, y0, 0.0, g0, b, g1, r, y_at);
      if (nfound < std::size(found)) found[nfound++] = {i, theta, y_at};
    }
    if (nfound == 0) return false;
    std::sort(found, found + nfound,
              [](const Found& a, const Found& b) { return a.theta < b.theta; });
    for (std::size_t k = 0; k < nfound; ++k) {
      r.events.push_back({found[k].index, t0 + found[k].theta, PoseOf(found[k].state)});
      if (opt_.events[found[k].index].terminal) {
        Finish(r, t0 + found[k].theta, found[k].state, true);
        return true;
      }
    }
    return false;
  }

  Stepper& stepper_;
  std::vector<double> schedule_breaks_;
  SimulationOptions opt_;
};

}  // namespace galvaplan::model::detail
