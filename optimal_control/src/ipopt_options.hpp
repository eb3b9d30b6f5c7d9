// Ipopt's settings, status and solution for galvaplan's collocation problems (private), shared
// by CollocationSolver and ReplanningProblem.
#pragma once

#include <IpIpoptApplication.hpp>

#include <Eigen/Core>

#include "galvaplan/model/field_schedule.hpp"
#include "galvaplan/optimal_control/collocation.hpp"
#include "transcription.hpp"

namespace galvaplan::optimal_control::detail {

/// galvaplan's Ipopt settings for a solve from a guess (`warm`: from a schedule that already
/// reaches the waypoints, or a re-plan's previous solution), after a mesh refinement
/// (`refinement`), then the user's ipopt_options. Throws std::invalid_argument naming the
/// option when Ipopt rejects one of those.
void ConfigureIpopt(Ipopt::IpoptApplication& app, const CollocationSolver::Options& options,
                    bool warm, bool refinement);

/// Ipopt's return as a termination (success includes an acceptable point).
CollocationSolver::Summary::Termination FromIpopt(Ipopt::SolverReturn status);

/// The schedule of a solution: a row per mesh node, at the node times (strictly increasing).
model::FieldSchedule ToSchedule(const Transcription& t, const Eigen::VectorXd& z);

}  // namespace galvaplan::optimal_control::detail
