// The field a control produces, and the schedule rows that record it (private to planners/).
//
// A control is a target field U. From the present field E₀ the applied field moves straight
// toward U at the rate limit ρ and then holds:
//   E(t) = E₀ + min(t, t_r) ρ (U − E₀)/|U − E₀|,   t_r = |U − E₀| / ρ,
// and with no limit (ρ = ∞) it jumps to U at t = 0⁺. The alternative the planner can be asked
// for (KinodynamicPlanner::Options::ControlMode::kFieldRate) makes the control the rate itself,
// U = dE/dt with |U| ≤ ρ: E(t) = E₀ + U t. The propagator evaluates E(t) inside its
// substeps; ScheduleBuilder writes the same E(t) as schedule rows (a row where the ramp ends,
// a row at the end of every control, collinear rows merged), so the schedule is exactly the
// field the planner simulated.
#pragma once

#include <cmath>
#include <limits>
#include <vector>

#include "galvaplan/model/field_schedule.hpp"

namespace galvaplan::planners::detail {

struct FieldRamp {
  model::FieldVector start;
  model::FieldVector target;  ///< U: the target field, or the rate when `is_rate`
  double rate = std::numeric_limits<double>::infinity();  ///< ρ [V/m/s]; ∞ = jumps
  bool is_rate = false;

  /// t_r: when the field reaches the target (0 for a jump or when start == target; ∞ for a
  /// rate control, which never ends its ramp).
  [[nodiscard]] double Duration() const {
    if (is_rate) return std::numeric_limits<double>::infinity();
    if (!std::isfinite(rate)) return 0.0;
    return (target - start).norm() / rate;
  }
  /// E(t) for t > 0 (at t = 0 the field is `start`; a jump's right limit is `target`).
  [[nodiscard]] model::FieldVector At(double t) const {
    if (is_rate) return start + t * target;
    const double tr = Duration();
    if (t >= tr) return target;
    return start + (t / tr) * (target - start);
  }
};

class ScheduleBuilder {
 public:
  /// The field at t = 0.
  explicit ScheduleBuilder(const model::FieldVector& initial_field);

  /// Appends a control: target `target` held (after its ramp) for `duration` seconds; or, when
  /// `is_rate`, the rate `target` applied for `duration` seconds.
  void Apply(const model::FieldVector& target, double duration, double rate, bool is_rate = false);

  [[nodiscard]] double time() const { return time_; }
  [[nodiscard]] const model::FieldVector& field() const { return field_; }

  /// The rows so far, collinear interior rows removed, as a schedule.
  [[nodiscard]] model::FieldSchedule Build() const;

 private:
  std::vector<model::FieldSchedule::Row> rows_;
  double time_ = 0.0;
  model::FieldVector field_;
};

}  // namespace galvaplan::planners::detail
