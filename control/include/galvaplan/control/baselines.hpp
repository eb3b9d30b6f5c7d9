// The two baseline controllers every other controller is compared with.
//
// OpenLoopController — plays a field schedule: E(t) = schedule(t) on the loop's clock, ignoring
// every measurement. What a plan alone does to a real cell. Finished once t ≥ the schedule's
// length (the last field then holds).
//
// PointAtWaypointController — the feedback of the 2005 rig (Ogawa et al. 2005; Sec. 3.8.1):
// the cell turns toward the field's direction (the cathode), so the field is aimed from the
// measured centre p at the next waypoint w,
//   E* = E_aim · (w − p) / |w − p|,   E_aim = aim_fraction · E_max,
// and the applied field moves toward E* by at most max_rate·Δt per tick (the straight line in
// the field plane, the quickest way within the rate limit). The next waypoint advances when the
// measured centre is inside its disc. No model, no plan, no estimate: a measurement-delayed
// pursuit that keeps the cell swimming toward the target (heading windows are not sought).
// Before the first frame the initial field holds; after the last waypoint the field holds and
// Finished() turns true.
#pragma once

#include <cstddef>

#include "galvaplan/control/controller.hpp"
#include "galvaplan/model/field_schedule.hpp"

namespace galvaplan::control {

class OpenLoopController final : public Controller {
 public:
  /// Keeps a copy of `schedule`.
  explicit OpenLoopController(model::FieldSchedule schedule);

  [[nodiscard]] const char* name() const noexcept override { return "open-loop"; }
  void Reset(const ControlContext& context) override;
  FieldVector Update(const Measurement& measurement) noexcept override;
  [[nodiscard]] bool Finished() const noexcept override { return finished_; }

 private:
  model::FieldSchedule schedule_;
  std::size_t hint_ = 0;
  bool finished_ = false;
};

class PointAtWaypointController final : public Controller {
 public:
  struct Options {
    /// E_aim as a fraction of the scenario's E_max, in (0, 1]. Default 1: full field, the
    /// fastest turning and swimming the model allows toward the target.
    double aim_fraction = 1.0;
    /// Throws std::invalid_argument naming the option when invalid.
    void Validate() const;
  };

  PointAtWaypointController() : PointAtWaypointController(Options{}) {}
  explicit PointAtWaypointController(const Options& options);

  [[nodiscard]] const char* name() const noexcept override { return "point"; }
  void Reset(const ControlContext& context) override;
  FieldVector Update(const Measurement& measurement) noexcept override;
  [[nodiscard]] bool Finished() const noexcept override;

  /// The index of the waypoint being aimed at (== the number of waypoints when done).
  [[nodiscard]] std::size_t next_waypoint() const { return next_; }

 private:
  Options options_;
  const model::Scenario* scenario_ = nullptr;
  double max_step_ = 0.0;  // largest field change per tick [V/m]; +inf when unlimited
  double aim_ = 0.0;       // E_aim [V/m]
  FieldVector field_ = FieldVector::Zero();
  std::size_t next_ = 0;
};

}  // namespace galvaplan::control
