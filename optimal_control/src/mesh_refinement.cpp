#include "mesh_refinement.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "galvaplan/model/integrators.hpp"
#include "galvaplan/model/verification.hpp"

namespace galvaplan::optimal_control::detail {
namespace {

constexpr double kReferenceStep = 5e-3;    // s: DP5 local error ≪ 1e-3 µm at this step
constexpr double kErrorBudgetShare = 0.5;  // of the smallest margin, for all of a leg's intervals

// The interval from node i on the swaying model (the cilia at φ + φ̄(t), Sec. 3.5) by the
// model's adaptive integrator, under the interval's linear field, from node time t0 on.
model::OverdampedDynamics::State SwayedStep(const model::OverdampedDynamics& dyn,
                                            const model::Scenario& s,
                                            const model::OverdampedDynamics::State& x, double t0,
                                            double h, const model::FieldVector& ea,
                                            const model::FieldVector& eb) {
  const model::SwayPath sway = model::PlannedSwayPath(s, t0, h);
  model::SimulationOptions so;
  so.duration = h;
  return model::AdaptiveIntegrator(dyn)
      .Simulate(x, model::FieldSchedule({{0.0, ea}, {h, eb}}), so, &sway)
      .final_state;
}

}  // namespace

std::vector<double> IntervalErrors(const Transcription& t, const Eigen::VectorXd& z,
                                   const model::Scenario& s, double kink_smoothing) {
  const model::OverdampedDynamics dynamics(s.cell, kink_smoothing);
  const model::OverdampedStepper stepper(dynamics);
  const double r_min = t.turning_radius();
  auto state = [&](int node) -> model::OverdampedDynamics::State {
    return model::OverdampedDynamics::State(z[Transcription::Index(node, 0)] * kMetresPerUnit,
                                            z[Transcription::Index(node, 1)] * kMetresPerUnit,
                                            z[Transcription::Index(node, 2)]);
  };
  auto field = [&](int node) -> model::FieldVector {
    return model::FieldVector(z[Transcription::Index(node, 3)], z[Transcription::Index(node, 4)]) *
           kVoltsPerMetrePerUnit;
  };
  std::vector<double> errors(static_cast<std::size_t>(t.intervals()));
  for (int i = 0; i < t.intervals(); ++i) {
    const double h = z[t.DurationIndex(t.LegOfInterval(i))] / t.Divisor(i);
    const int steps = std::max(1, static_cast<int>(std::ceil(h / kReferenceStep)));
    const model::FieldVector ea = field(i), eb = field(i + 1);
    model::OverdampedDynamics::State x = state(i);
    if (t.has_sway()) {
      x = SwayedStep(dynamics, s, x, t.NodeTime(z, i), h, ea, eb);
      const model::OverdampedDynamics::State d = x - state(i + 1);
      errors[static_cast<std::size_t>(i)] = std::max(d.head<2>().norm(), r_min * std::abs(d[2]));
      continue;
    }
    for (int k = 0; k < steps; ++k) {
      const model::FieldVector e0 = ea + (eb - ea) * (static_cast<double>(k) / steps);
      const model::FieldVector e1 = ea + (eb - ea) * (static_cast<double>(k + 1) / steps);
      x = stepper.Step(x, e0, e1, h / steps);
    }
    const model::OverdampedDynamics::State d = x - state(i + 1);
    errors[static_cast<std::size_t>(i)] = std::max(d.head<2>().norm(), r_min * std::abs(d[2]));
  }
  return errors;
}

double IntervalErrorTolerance(const model::Scenario& s, const CollocationSolver::Options& o,
                              int intervals) {
  double margin = std::numeric_limits<double>::infinity();
  for (const model::Waypoint& w : s.waypoints)
    margin = std::min(margin, o.waypoint_margin * w.radius);
  if (!s.obstacles.empty()) margin = std::min(margin, o.obstacle_margin);
  return kErrorBudgetShare * margin / std::max(intervals, 1);
}

std::vector<std::vector<double>> RefinedFractions(const Transcription& t,
                                                  const std::vector<double>& errors,
                                                  double tolerance, int* split) {
  const bool any =
      std::any_of(errors.begin(), errors.end(), [&](double e) { return e > tolerance; });
  std::vector<std::vector<double>> out(static_cast<std::size_t>(t.legs()));
  *split = 0;
  for (int i = 0; i < t.intervals(); ++i) {
    auto& leg = out[static_cast<std::size_t>(t.LegOfInterval(i))];
    const double f = t.Fraction(i);
    if (!any || errors[static_cast<std::size_t>(i)] > tolerance) {
      leg.push_back(0.5 * f);
      leg.push_back(0.5 * f);
      ++*split;
    } else {
      leg.push_back(f);
    }
  }
  return out;
}

}  // namespace galvaplan::optimal_control::detail
