// Local mesh refinement (private).
//
// The error of interval i: start an accurate integration (Dormand–Prince 5 steps of at most
// 5 ms, model::OverdampedStepper) of the same overdamped model at node i, under the interval's
// linear field, and compare it with node i+1 after h_i:
//   e_i = max(|ΔX, ΔY|, R_min |Δφ|)   [m]
// (a heading error δφ costs about R_min δφ of position by the next turn). Intervals with e_i above
// the tolerance are halved. The tolerance is the smallest margin the solution has to spare — the
// waypoint discs' shrink (waypoint_margin · radius) and obstacle_margin — shared among the
// intervals of the largest leg, times kErrorBudgetShare (errors along a leg add up roughly
// linearly, and the full model's own lag of ≲ 0.5 µm needs room too).
#pragma once

#include <Eigen/Core>
#include <vector>

#include "galvaplan/model/scenario.hpp"
#include "transcription.hpp"

namespace galvaplan::optimal_control::detail {

/// e_i of every interval [m] for the solution z of t.
std::vector<double> IntervalErrors(const Transcription& t, const Eigen::VectorXd& z,
                                   const model::Scenario& s, double kink_smoothing);

/// The tolerance on e_i [m] for the scenario, the options and a mesh whose largest leg has
/// `intervals` intervals.
double IntervalErrorTolerance(const model::Scenario& s, const CollocationSolver::Options& o,
                              int intervals);

/// t's leg fractions with every interval whose error exceeds `tolerance` halved; with every
/// interval halved when none does (the failure then lies elsewhere: a finer mesh everywhere is
/// the fallback). `split` gets the number of intervals halved.
std::vector<std::vector<double>> RefinedFractions(const Transcription& t,
                                                  const std::vector<double>& errors,
                                                  double tolerance, int* split);

}  // namespace galvaplan::optimal_control::detail
