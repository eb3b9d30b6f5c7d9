#include "field_ramp.hpp"

#include <algorithm>

namespace galvaplan::planners::detail {

ScheduleBuilder::ScheduleBuilder(const model::FieldVector& initial_field) : field_(initial_field) {
  rows_.push_back({0.0, initial_field});
}

void ScheduleBuilder::Apply(const model::FieldVector& target, double duration, double rate,
                            bool is_rate) {
  if (!(duration > 0.0)) return;
  const FieldRamp ramp{field_, target, rate, is_rate};
  const double tr = ramp.Duration();
  if (is_rate) {
    // linear over the whole control: the end row below is all it needs
  } else if (!std::isfinite(rate)) {
    if (target != field_) rows_.push_back({time_, target});  // a jump: two rows at one time
  } else if (tr > 0.0 && tr < duration) {
    rows_.push_back({time_ + tr, target});
  }
  time_ += duration;
  field_ = ramp.At(duration);
  rows_.push_back({time_, field_});
}

model::FieldSchedule ScheduleBuilder::Build() const {
  // Drop an interior row that lies on the line through its neighbours (the same ramp or the same
  // hold continued across controls); never a row of a jump.
  constexpr double kCollinearTolerance = 1e-9;  // V/m: far below any bound's resolution
  std::vector<model::FieldSchedule::Row> out;
  out.reserve(rows_.size());
  for (std::size_t i = 0; i < rows_.size(); ++i) {
    const bool interior = !out.empty() && i + 1 < rows_.size();
    if (interior) {
      const auto& a = out.back();
      const auto& b = rows_[i];
      const auto& c = rows_[i + 1];
      if (a.time < b.time && b.time < c.time) {
        const double s = (b.time - a.time) / (c.time - a.time);
        const model::FieldVector on_line = a.field + s * (c.field - a.field);
        if ((on_line - b.field).norm() <= kCollinearTolerance) continue;
      }
    }
    out.push_back(rows_[i]);
  }
  return model::FieldSchedule(std::move(out));
}

}  // namespace galvaplan::planners::detail
