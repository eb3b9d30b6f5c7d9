// The steered initial guess (private): a field schedule from a feedback law on the overdamped
// model, shaped like the minimum-time optima it seeds.
//
// The minimum-time optima swim in arcs with the field held about 70° off the heading (where the
// cell is twice as fast as aligned, Fig. 5: 1,588 against 800 µm/s at 5 V/cm), turning toward
// the cathode at ~250°/s, and switch the side of the field a few times per leg (docs/
// optimal_control.md, "Steered guess"). The law reproduces that shape:
//   E = E_max at ψ = φ + σ α (α = kArcFieldAngle, σ = ±1 the side), the field moved toward that
//   target within the rate limit (rotating at full magnitude when the target is near, dipping
//   toward kSwingMagnitude · E_max while the field swings to the other side);
//   every 10 ms, a prediction (10 ms steps) of holding σ and of switching now: if either hits
//   the waypoint's shrunk disc, the earlier one is taken and held until the predicted hit
//   (predictions resume should the law's own path miss); else σ flips when the heading has
//   overshot the bearing to the waypoint by kWeaveOvershoot (a weave).
// The schedule is then re-simulated by ScheduleGuess (initial_guess.hpp), so the guess is
// consistent with the dynamics and within the field's bounds and rate limit. It ignores
// obstacles, walls and heading windows. Measured (docs/optimal_control.md): on the four examples
// without obstacles or walls 26–55 iterations against 52–81 from the straight legs; on 40 random
// three-waypoint chains 11 % fewer iterations, optima 1.0 % slower in sum, and the law misses a
// waypoint on about a third of them (14–15 of 40 in the prototype's runs; then the straight legs
// are used, as when it meets a wall or an obstacle).
#pragma once

#include <optional>
#include <string>

#include "galvaplan/model/field_schedule.hpp"
#include "galvaplan/model/scenario.hpp"

namespace galvaplan::optimal_control::detail {

/// The steered schedule through the scenario's waypoints, each reached within (1 −
/// waypoint_margin) of its radius; std::nullopt when the law misses one within a leg's time
/// budget (a few times its length at cruise speed; the scenario's max_duration_s in all), or when
/// its path comes within obstacle_margin of an obstacle or within chamber_margin of a wall — the
/// law does not know them, and a guess through them is a poor start (the obstacle example: 67
/// iterations from it against 55, the wall 203 against 99). `why` (optional) gets the reason, e.g.
/// "its path enters obstacle 2 at t = 0.41 s".
std::optional<model::FieldSchedule> SteeredSchedule(const model::Scenario& scenario,
                                                    double waypoint_margin, double obstacle_margin,
                                                    double chamber_margin,
                                                    std::string* why = nullptr);

}  // namespace galvaplan::optimal_control::detail
