#include "ipopt_options.hpp"

#include <IpRegOptions.hpp>

#include <climits>
#include <cmath>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <vector>

#include "kkt_ldlt.hpp"

namespace galvaplan::optimal_control::detail {
namespace {

// The first barrier parameter of a solve from the straight legs (docs/optimal_control.md,
// "Barrier strategy").
constexpr double kFirstBarrier = 1e-2;
// From a given schedule (which already reaches the waypoints) a smaller first barrier keeps the
// solve near it: from the re-simulated optimum of each example 14–33 iterations at 1e-4, 22–83 at
// 1e-2. From RRT's schedules (the ompl+collocation pipeline, 50 seeds × 7 examples) both verify
// about as often (336 against 338 of 350). The steered guess is such a schedule.
constexpr double kWarmStartBarrier = 1e-4;
// Barrier parameter and push off the bounds for the solves after a mesh refinement, which start
// from the interpolated coarse optimum (docs/optimal_control.md, "Barrier strategy").
constexpr double kRefinementBarrier = 1e-6;
constexpr double kRefinementBoundPush = 1e-5;

}  // namespace

void ConfigureIpopt(Ipopt::IpoptApplication& app, const CollocationSolver::Options& options,
                    bool warm, bool refinement) {
  app.Options()->SetIntegerValue("print_level", options.verbose ? 5 : 0);
  app.Options()->SetStringValue("sb", "yes");
  app.Options()->SetNumericValue("tol", options.tolerance);
  app.Options()->SetIntegerValue("max_iter", options.max_iterations);
  // A monotone barrier from μ = 1e-2 (docs/optimal_control.md, "Barrier strategy"): fewer
  // iterations than Ipopt's adaptive strategy on the examples and on random chains, whose
  // quality-function oracle also costs extra solves per iteration.
  app.Options()->SetStringValue("mu_strategy", "monotone");
  app.Options()->SetNumericValue("mu_init", warm ? kWarmStartBarrier : kFirstBarrier);
  app.Options()->SetNumericValue("constr_viol_tol", 1e-8);
  // Minimum-time problems are flat along the weave directions; accept a point that stays
  // near-optimal for a few iterations (it is verified on the full model anyway).
  app.Options()->SetNumericValue("acceptable_tol", 1e3 * options.tolerance);
  app.Options()->SetIntegerValue("acceptable_iter", 5);
  app.Options()->SetNumericValue("acceptable_constr_viol_tol", 1e-8);
  app.Options()->SetNumericValue("bound_relax_factor", 0.0);
  // The transcription is scaled to O(1) (mm, rad, V/cm, s); MUMPS's own scaling of every KKT
  // matrix then costs more than it gives: 26 % of MUMPS's time over the seven examples (902
  // against 1,221 ms, medians of 3 interleaved runs), optima equal or better. ipopt_options
  // can set it back (mumps_scaling 77).
  app.Options()->SetIntegerValue("mumps_scaling", 0);
  if (options.linear_solver == CollocationSolver::Options::LinearSolver::kSparseLdlt) {
    detail::InstallKktLdltAsMa27();
    app.Options()->SetStringValue("linear_solver", "ma27");
    // MC19 (HSL) is not there to scale the system, and the NLP is scaled already.
    app.Options()->SetStringValue("linear_system_scaling", "none");
  }
  if (refinement) {
    // A refinement starts next to the coarse optimum: a small fixed barrier and a small push
    // off the bounds keep it there (the adaptive barrier re-opens the problem: the obstacle
    // example's second solve on the doubled mesh took 41 iterations with it, 18 so).
    app.Options()->SetStringValue("mu_strategy", "monotone");
    app.Options()->SetNumericValue("mu_init", kRefinementBarrier);
    for (const char* push : {"bound_push", "bound_frac", "slack_bound_push", "slack_bound_frac"}) {
      app.Options()->SetNumericValue(push, kRefinementBoundPush);
    }
  }
  app.Options()->SetStringValue(
      "hessian_approximation",
      options.hessian == CollocationSolver::Options::Hessian::kExact ? "exact" : "limited-memory");
  for (const auto& [name, value] : options.ipopt_options) {
    // Debian's Ipopt is built with MUMPS only; "ma27" is galvaplan's LDLᵀ behind the MA27
    // interface. Any other solver would fail only at the solve (status -12).
    if (name == "linear_solver" && value != "mumps" && value != "ma27") {
      throw std::invalid_argument(
          "CollocationSolver::Options::ipopt_options: linear_solver = \"" + value +
          "\" is not available in this Ipopt (mumps, or ma27: galvaplan's sparse LDLT)");
    }
    // Ipopt's options are typed: ask its registry for the type and call that setter only (a
    // setter of the wrong type prints a complaint to stdout before failing).
    Ipopt::OptionsList& list = *app.Options();
    const Ipopt::SmartPtr<const Ipopt::RegisteredOption> registered =
        app.RegOptions()->GetOption(name);
    bool accepted = false;
    if (Ipopt::IsValid(registered)) {
      char* end = nullptr;
      switch (registered->Type()) {
        case Ipopt::OT_Number: {
          const double v = std::strtod(value.c_str(), &end);
          accepted = !value.empty() && *end == '\0' && list.SetNumericValue(name, v, true, true);
          break;
        }
        case Ipopt::OT_Integer: {
          const long v = std::strtol(value.c_str(), &end, 10);
          accepted = !value.empty() && *end == '\0' && v >= INT_MIN && v <= INT_MAX &&
                     list.SetIntegerValue(name, static_cast<int>(v), true, true);
          break;
        }
        case Ipopt::OT_String:
          accepted = list.SetStringValue(name, value, true, true);
          break;
        default:
          break;
      }
    }
    if (!accepted) {
      throw std::invalid_argument("CollocationSolver::Options::ipopt_options: Ipopt rejects " +
                                  name + " = \"" + value + "\"" +
                                  (Ipopt::IsValid(registered) ? "" : " (no such option)"));
    }
  }
}

CollocationSolver::Summary::Termination FromIpopt(Ipopt::SolverReturn status) {
  using Termination = CollocationSolver::Summary::Termination;
  switch (status) {
    case Ipopt::SUCCESS:
    case Ipopt::STOP_AT_ACCEPTABLE_POINT:
      return Termination::kSuccess;
    case Ipopt::LOCAL_INFEASIBILITY:
      return Termination::kInfeasible;
    case Ipopt::MAXITER_EXCEEDED:
      return Termination::kIterationLimit;
    default:
      return Termination::kSolverFailure;
  }
}

model::FieldSchedule ToSchedule(const Transcription& t, const Eigen::VectorXd& z) {
  std::vector<model::FieldSchedule::Row> rows;
  rows.reserve(static_cast<std::size_t>(t.nodes()));
  for (int j = 0; j < t.nodes(); ++j) {
    double time = t.NodeTime(z, j);
    if (!rows.empty() && time <= rows.back().time) time = std::nextafter(rows.back().time, 1e9);
    rows.push_back({time, model::FieldVector(z[t.FieldIndex(j, 0)], z[t.FieldIndex(j, 1)]) *
                              kVoltsPerMetrePerUnit});
  }
  // Node 0's field is fixed to a given start field; the scaling's round trip (x / 100 * 100)
  // can move it by an ulp, and a schedule that continues another must join it exactly.
  if (t.scenario().start_field && !rows.empty()) rows.front().field = *t.scenario().start_field;
  return model::FieldSchedule(rows);
}

}  // namespace galvaplan::optimal_control::detail
