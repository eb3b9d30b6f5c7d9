// Independent reference solutions for the integrator tests: Boost.Odeint's controlled
// runge_kutta_dopri5 at tight tolerances, integrated segment by segment between the schedule's
// row times (the field is linear inside a segment and evaluated from that segment's rows, so no
// stage sees the other side of a jump).
#pragma once

#include <array>
#include <boost/numeric/odeint.hpp>

#include "galvaplan/model/dynamics.hpp"
#include "galvaplan/model/field_schedule.hpp"

namespace galvaplan::testing {

template <typename Dynamics>
typename Dynamics::State ReferenceSolution(const Dynamics& dyn,
                                           const typename Dynamics::State& initial,
                                           const model::FieldSchedule& schedule, double duration,
                                           double tolerance = 1e-14) {
  namespace odeint = boost::numeric::odeint;
  constexpr int n = Dynamics::kStateSize;
  using Array = std::array<double, n>;
  using State = typename Dynamics::State;
  Array x;
  for (int i = 0; i < n; ++i)
    x[i] = initial[i];
  const auto& rows = schedule.rows();
  // Segment k spans [rows[k].time, rows[k+1].time) for rows with distinct times.
  double t = 0.0;
  std::size_t k = 0;
  while (t < duration) {
    while (k + 1 < rows.size() && rows[k + 1].time <= t)
      ++k;
    const bool last = k + 1 >= rows.size();
    const double t_end = last ? duration : std::min(duration, rows[k + 1].time);
    const model::FieldVector ea = rows.empty() ? model::FieldVector::Zero() : rows[k].field;
    const model::FieldVector eb = last ? ea : rows[k + 1].field;
    const double ta = rows.empty() ? 0.0 : rows[k].time;
    const double tb = last ? ta + 1.0 : rows[k + 1].time;
    auto rhs = [&](const Array& y, Array& dy, double tt) {
      const double s = last ? 0.0 : (tt - ta) / (tb - ta);
      const model::FieldVector e = ea + s * (eb - ea);
      State q;
      for (int i = 0; i < n; ++i)
        q[i] = y[i];
      const State d = dyn.Derivative(q, e);
      for (int i = 0; i < n; ++i)
        dy[i] = d[i];
    };
    odeint::integrate_adaptive(
        odeint::make_controlled<odeint::runge_kutta_dopri5<Array>>(tolerance, tolerance), rhs, x, t,
        t_end, 1e-7);
    t = t_end;
  }
  State out;
  for (int i = 0; i < n; ++i)
    out[i] = x[i];
  return out;
}

}  // namespace galvaplan::testing
