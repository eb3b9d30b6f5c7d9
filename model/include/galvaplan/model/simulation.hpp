// Forward simulation of a cell under a field schedule: options, events and results shared by
// the integrators of integrators.hpp.
//
// A simulation starts at t = 0 from a given state and runs for `duration` seconds, or until the
// first occurrence of a terminal event. Steps never cross a row time of the schedule (so jumps
// are honoured exactly and the field is linear within every step) nor an output time (so
// outputs are states of the integrator, not interpolations). Events are located by re-stepping
// from the start of the step in which they occur, to `event_time_tolerance`.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <vector>

namespace galvaplan::model {

/// Position [m] and heading [rad] of the cell: what events and outputs look at.
struct Pose {
  double x = 0.0;
  double y = 0.0;
  double heading = 0.0;
};

struct SimulationEvent {
  enum class Kind {
    kHeadingCrossing,  ///< the heading state (unwrapped) crosses `heading`
    kWithinRadius,     ///< the centre comes within `radius` of `point` (entering only)
  };
  Kind kind = Kind::kHeadingCrossing;
  double heading = 0.0;                             ///< [rad]
  Eigen::Vector2d point = Eigen::Vector2d::Zero();  ///< [m]
  double radius = 0.0;                              ///< [m]
  bool terminal = false;                            ///< stop the simulation at the first occurrence

  static SimulationEvent HeadingCrossing(double heading, bool terminal = true) {
    SimulationEvent e;
    e.kind = Kind::kHeadingCrossing;
    e.heading = heading;
    e.terminal = terminal;
    return e;
  }
  static SimulationEvent WithinRadius(const Eigen::Vector2d& point, double radius,
                                      bool terminal = false) {
    SimulationEvent e;
    e.kind = Kind::kWithinRadius;
    e.point = point;
    e.radius = radius;
    e.terminal = terminal;
    return e;
  }
};

struct EventOccurrence {
  std::size_t event = 0;  ///< index into SimulationOptions::events
  double time = 0.0;      ///< [s]
  Pose pose;
};

struct SimulationOptions {
  /// Simulated time [s], > 0 and finite.
  double duration = 1.0;
  /// Spacing of output samples [s]; 0 records only the initial and the final state.
  double output_interval = 0.0;
  std::vector<SimulationEvent> events;
  /// Events are located to within this time [s].
  double event_time_tolerance = 1e-9;

  /// Throws std::invalid_argument naming the option when invalid.
  void Validate() const;
};

template <typename State>
struct SimulationResult {
  std::vector<double> times;  ///< output times [s], from 0 (and the final time)
  std::vector<State> states;  ///< states at `times`
  State final_state;
  double final_time = 0.0;
  std::vector<EventOccurrence> events;
  bool stopped_by_event = false;
  long steps = 0;           ///< accepted steps
  long rejected_steps = 0;  ///< steps rejected by error control (adaptive integrators)
  long event_steps = 0;     ///< extra steps spent locating events
};

}  // namespace galvaplan::model
