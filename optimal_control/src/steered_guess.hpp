// The steered initial guess (private): a field schedule from a steering law on the overdamped
// model, shaped like the minimum-time optima it seeds.
//
// The minimum-time optima swim in arcs with the field held about 70° off the heading (where the
// cell is twice as fast as aligned, Fig. 5: 1,588 against 800 µm/s at 5 V/cm), turning toward
// the cathode at ~250°/s, and switch the side of the field about once per leg (docs/
// optimal_control.md, "Initial guess"). The law swims that shape, one leg at a time:
//   E = E_max at ψ = φ + σ α (α = kArcFieldAngle, σ = ±1 the side), the field moved toward that
//   target within the rate limit (rotating at full magnitude when the target is near, dipping
//   toward kSwingMagnitude · E_max while the field swings to the other side), one
//   OverdampedStepper step of 20 ms at a time;
//   at a leg's start, a search over two-arc manoeuvres — side σ₁ held for τ ∈ [0, 1.5 s], then
//   −σ₁ — simulated with the law's own steps, for the one that reaches the waypoint's shrunk disc
//   with the lowest time + (turn the next leg needs from the arrival heading) / (turn rate);
//   the manoeuvre is then flown as found; with none that hits, the law weaves (σ flips once the
//   heading overshoots the bearing by 60°) and searches again every 0.1 s.
// The schedule (a row per step) is re-simulated by ScheduleGuess (initial_guess.hpp), so the
// guess is consistent with the dynamics and within the field's bounds and rate limit. The search
// keeps only branches clear of the walls and obstacles, and a leg the straight legs detour round
// obstacles (LegPolyline) is flown corner by corner — a corner counts as passed on its disc or
// through its gate (a segment from the corner outward, away from the obstacle), and the
// manoeuvre to it is the best one after which the next corner or the waypoint can still be
// reached; heading windows are ignored. A path that
// still meets a wall or an obstacle (the weave between searches is blind to them), loops (its
// heading spans more than the bearing error plus kLoopSlack) or misses a waypoint is no guess,
// and the solver takes the straight legs instead. What it gains on the examples and on random
// chains: docs/optimal_control.md, "Measured".
#pragma once

#include <optional>
#include <string>

#include "galvaplan/model/field_schedule.hpp"
#include "galvaplan/model/scenario.hpp"

namespace galvaplan::optimal_control::detail {

/// The steered schedule through the scenario's waypoints, each reached within (1 −
/// waypoint_margin) of its radius; std::nullopt when the law misses one within a leg's time
/// budget (a few times its length at cruise speed; the scenario's max_duration_s in all), when
/// its path comes within obstacle_margin of an obstacle or within chamber_margin of a wall — the
/// law does not know them, and a guess through them is a poor start (the obstacle example: 67
/// iterations from it against 55, the wall 203 against 99, measured with the law's prototype) —
/// or when a leg loops. `why` (optional) gets the reason: "it misses waypoint 1", "its path
/// enters obstacle 2 at t = 0.41 s", "it loops on leg 0".
std::optional<model::FieldSchedule> SteeredSchedule(const model::Scenario& scenario,
                                                    double waypoint_margin, double obstacle_margin,
                                                    double chamber_margin,
                                                    std::string* why = nullptr);

}  // namespace galvaplan::optimal_control::detail
