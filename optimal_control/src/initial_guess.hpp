// Initial guesses for the collocation solver (private): node values of a Transcription.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "galvaplan/model/field_schedule.hpp"
#include "galvaplan/model/scenario.hpp"
#include "transcription.hpp"

namespace galvaplan::optimal_control::detail {

/// The way the straight-legs guess takes from `from` to `to`, as a polyline [from, …, to]: the
/// segment when clear; else round the first obstacle on it by one corner (on the side the
/// segment passes; with `side` +1 or −1, on the left or the right of the segment when that
/// corner is clear); else, when that is blocked too (a wall, a cluster), a grid shortest path
/// pulled taut (guess_path.hpp).
std::vector<Eigen::Vector2d> LegPolyline(const model::Scenario& s, const Eigen::Vector2d& from,
                                         const Eigen::Vector2d& to, double obstacle_margin,
                                         int side = 0);

/// The side of the segment from the start to the first waypoint (+1 left, −1 right) on which
/// the first leg of `guess` passes the first obstacle on that segment; 0 when the leg offers no
/// choice of side (no obstacle on it, or one side blocked).
int FirstLegSide(const Transcription& t, const model::Scenario& s, const Eigen::VectorXd& guess,
                 double obstacle_margin);

/// Straight legs at cruise speed (aligned, at 0.8 E_max: inside the field's bound, see
/// kGuessFieldFraction) with the field along each leg; a leg to a waypoint more than 135° off
/// the heading — the first leg: more than 60° off the start heading,
/// the waypoint outside the tightest circle on its side — starts on the tightest turn; a first
/// waypoint inside that circle is reached by the tightest turn away from it, then toward it; a leg
/// that crosses an obstacle bends around it. With `round_inside`, a direct leg whose waypoint
/// lies inside the tightest turning circle on its own side (unreachable by turning toward it)
/// goes round the other side first — the fallback guess after the default one failed: as a default
/// it made 13 of 100 random chains 30–70 % slower that solve without it. `legs_rounded` gets the
/// number of legs it changed. `first_leg_side` (+1 left, −1 right) takes the first leg round its
/// first obstacle on that side of the segment (LegPolyline).
Eigen::VectorXd StraightLegsGuess(const Transcription& t, const model::Scenario& s,
                                  double obstacle_margin, bool round_inside = false,
                                  int* legs_rounded = nullptr, int first_leg_side = 0);

/// The nodes of a given schedule: simulated (overdamped) until each waypoint in turn is reached.
/// Returns false if a waypoint is not reached within the schedule.
bool ScheduleGuess(const Transcription& t, const model::Scenario& s,
                   const model::FieldSchedule& schedule, Eigen::VectorXd& guess);

/// `schedule` changed to start at `start` [V/m] and reach its own values within `rate` [V/m/s]
/// (0: unlimited, the schedule is returned as it is): over the first t_r = |E(0) − start| / rate
/// seconds the field is start + (E(t) − start) · t / t_r.
model::FieldSchedule RampFrom(const model::FieldSchedule& schedule, const model::FieldVector& start,
                              double rate);

/// Sets node 0's field of the guess to the scenario's start field, when it has one.
void PinStartField(const Transcription& t, const model::Scenario& s, Eigen::VectorXd& guess);

/// A schedule that reaches the first legs' waypoints and then stops (the rest of a previous
/// solution, when a window or a re-plan moves on along the route): its simulated nodes for the
/// legs it reaches, straight legs from where it ends for the others. Returns the number of legs
/// the schedule covered; 0 (and no guess) when it reaches not even the first waypoint. A
/// schedule that passes a disc by within `capture` [m] of its edge counts as reaching it, the
/// leg ending at its closest approach.
int ContinuationGuess(const Transcription& t, const model::Scenario& s,
                      const model::FieldSchedule& schedule, double obstacle_margin,
                      Eigen::VectorXd& guess, double capture = 0.0);

/// The solution `z` of `coarse` on the mesh of `fine` (any mesh of the same legs), by linear
/// interpolation of states and fields at the fine nodes' places in their legs.
Eigen::VectorXd Refine(const Transcription& coarse, const Eigen::VectorXd& z,
                       const Transcription& fine);

}  // namespace galvaplan::optimal_control::detail
