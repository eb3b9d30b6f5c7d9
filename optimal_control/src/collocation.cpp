#include "galvaplan/optimal_control/collocation.hpp"

#include <IpIpoptApplication.hpp>
#include <IpRegOptions.hpp>
#include <IpSolveStatistics.hpp>

#include <unistd.h>
#include <chrono>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "guess_path.hpp"
#include "initial_guess.hpp"
#include "ipopt_problem.hpp"
#include "kkt_ldlt.hpp"
#include "mesh_refinement.hpp"
#include "steered_guess.hpp"
#include "transcription.hpp"

namespace galvaplan::optimal_control {
namespace {

using Termination = CollocationSolver::Summary::Termination;

// The first barrier parameter of a solve from the straight legs (docs/optimal_control.md,
// "Barrier strategy").
constexpr double kFirstBarrier = 1e-2;
// From a given schedule (which already reaches the waypoints) a smaller first barrier keeps the
// solve near it: from the re-simulated optimum of each example 14–33 iterations at 1e-4, 22–83 at
// 1e-2. From RRT's schedules (the ompl+collocation pipeline, 50 seeds × 7 examples) both verify
// about as often (336 against 338 of 350). The steered guess is such a schedule.
constexpr double kWarmStartBarrier = 1e-4;
// Barrier parameter and push off the bounds for the solves after a mesh refinement, which start
// from the interpolated coarse optimum (docs/optimal_control.md).
constexpr double kRefinementBarrier = 1e-6;
constexpr double kRefinementBoundPush = 1e-5;

Termination FromIpopt(Ipopt::SolverReturn status) {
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

// "waypoint k cannot be reached: …" when the obstacles provably separate a leg's ends, else "".
std::string EnclosedWaypoint(const model::Scenario& s) {
  Eigen::Vector2d from(s.start.x, s.start.y);
  for (std::size_t k = 0; k < s.waypoints.size(); ++k) {
    const Eigen::Vector2d to = s.waypoints[k].position;
    if (detail::ProvablySeparated(s, from, to, 0.0)) {
      return "waypoint " + std::to_string(k) + " cannot be reached: the obstacles (and the " +
             "chamber) separate it from " +
             (k == 0 ? std::string("the start") : "waypoint " + std::to_string(k - 1));
    }
    from = to;
  }
  return {};
}

model::FieldSchedule ToSchedule(const detail::Transcription& t, const Eigen::VectorXd& z) {
  std::vector<model::FieldSchedule::Row> rows;
  rows.reserve(static_cast<std::size_t>(t.nodes()));
  for (int j = 0; j < t.nodes(); ++j) {
    double time = t.NodeTime(z, j);
    if (!rows.empty() && time <= rows.back().time) time = std::nextafter(rows.back().time, 1e9);
    rows.push_back({time, model::FieldVector(z[detail::Transcription::Index(j, 3)],
                                             z[detail::Transcription::Index(j, 4)]) *
                              detail::kVoltsPerMetrePerUnit});
  }
  return model::FieldSchedule(rows);
}

}  // namespace

const char* TerminationName(Termination termination) {
  switch (termination) {
    case Termination::kSuccess:
      return "success";
    case Termination::kVerificationFailed:
      return "verification_failed";
    case Termination::kInfeasible:
      return "infeasible";
    case Termination::kIterationLimit:
      return "iteration_limit";
    case Termination::kSolverFailure:
      return "solver_failure";
    case Termination::kInvalidProblem:
      return "invalid_problem";
  }
  return "unknown";
}

std::string CollocationSolver::Options::ValidationError() const {
  if (intervals_per_leg < 2 || intervals_per_leg > 5000)
    return "intervals_per_leg must be in [2, 5000]";
  if (max_refinements < 0 || max_refinements > 6) return "max_refinements must be in [0, 6]";
  if (!(tolerance > 0.0 && tolerance < 1.0)) return "tolerance must be in (0, 1)";
  if (max_iterations < 1) return "max_iterations must be >= 1";
  if (!(kink_smoothing >= 0.0 && kink_smoothing <= 0.5))
    return "kink_smoothing must be in [0, 0.5]";
  if (!(waypoint_margin >= 0.0 && waypoint_margin < 1.0))
    return "waypoint_margin must be in [0, 1)";
  if (!(obstacle_margin >= 0.0 && obstacle_margin < 1e-3))
    return "obstacle_margin must be in [0, 1 mm)";
  if (!(chamber_margin >= 0.0 && chamber_margin < 1e-3))
    return "chamber_margin must be in [0, 1 mm)";
  if (!(rate_penalty >= 0.0 && std::isfinite(rate_penalty))) return "rate_penalty must be >= 0";
  if (initial_guess != InitialGuess::kStraightLegs && initial_guess != InitialGuess::kSteered)
    return "initial_guess must be kStraightLegs or kSteered";
  return {};
}

void CollocationSolver::Options::Validate() const {
  if (const std::string e = ValidationError(); !e.empty()) {
    throw std::invalid_argument("CollocationSolver::Options: " + e);
  }
}

CollocationSolver::CollocationSolver() : CollocationSolver(Options{}) {}

CollocationSolver::CollocationSolver(Options options) : options_(std::move(options)) {
  options_.Validate();
}

std::string CollocationSolver::Summary::BriefReport() const {
  std::ostringstream os;
  os.precision(4);
  os << "collocation: " << TerminationName(termination) << ", duration " << duration << " s, "
     << iterations << " Ipopt iterations in " << solves << " solve(s), " << solve_time * 1e3
     << " ms";
  return os.str();
}

std::string CollocationSolver::Summary::FullReport() const {
  std::ostringstream os;
  os.precision(6);
  os << BriefReport() << "\n"
     << "  message:              " << message << "\n"
     << "  objective:            " << objective << "\n"
     << "  schedule duration:    " << duration << " s\n"
     << "  mesh intervals:       " << intervals << " (last solve, all legs)\n"
     << "  constraint violation: " << constraint_violation << " (scaled)\n";
  if (derivative_check_passed) {
    os << "  derivative checker:   " << (*derivative_check_passed ? "clean" : "ERRORS") << "\n";
  }
  return os.str();
}

CollocationSolver::Result CollocationSolver::Solve(const model::Scenario& scenario,
                                                   const model::FieldSchedule* warm_start) const {
  scenario.Validate();
  const auto start_time = std::chrono::steady_clock::now();
  Result result;
  Summary& summary = result.summary;
  std::string fallback_note;  // prefixed to the final message when the fallback guess ran
  auto finish = [&]() -> Result& {
    summary.message = fallback_note + summary.message;
    summary.solve_time =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start_time).count();
    return result;
  };
  if (scenario.objective == model::Objective::kMinEnergy && !scenario.max_duration) {
    summary.termination = Termination::kInvalidProblem;
    summary.message =
        "min_energy needs max_duration_s: without a time bound the energy falls "
        "forever by going slower";
    return finish();
  }

  auto transcription =
      std::make_unique<detail::Transcription>(scenario, options_, options_.intervals_per_leg);
  Eigen::VectorXd z;
  bool warm = warm_start && detail::ScheduleGuess(*transcription, scenario, *warm_start, z);
  // The steered guess is a simulated schedule like a warm start (the same small barrier); when
  // the law gives way (a wall, an obstacle, a loop, a miss), or the first solve from it fails,
  // the straight legs take over.
  bool steered = false;
  if (!warm && options_.initial_guess == Options::InitialGuess::kSteered) {
    std::string why;
    const std::optional<model::FieldSchedule> law =
        detail::SteeredSchedule(scenario, options_.waypoint_margin, options_.obstacle_margin,
                                options_.chamber_margin, &why);
    steered = law && detail::ScheduleGuess(*transcription, scenario, *law, z);
    warm = steered;
    if (!steered) {
      fallback_note = "no steered guess (" +
                      (law ? std::string("its re-simulation misses a waypoint") : why) +
                      "); from the straight legs: ";
    }
  }
  if (!warm) z = detail::StraightLegsGuess(*transcription, scenario, options_.obstacle_margin);

  // The fallback guess, tried once when the first solve from the straight legs fails: legs to a
  // waypoint inside the tightest turning circle on its side go round the other side first.
  bool fallback_tried = false;
  for (int attempt = 0; attempt <= options_.max_refinements; ++attempt) {
    Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
    app->Options()->SetIntegerValue("print_level", options_.verbose ? 5 : 0);
    app->Options()->SetStringValue("sb", "yes");
    app->Options()->SetNumericValue("tol", options_.tolerance);
    app->Options()->SetIntegerValue("max_iter", options_.max_iterations);
    // A monotone barrier from μ = 1e-2 (docs/optimal_control.md, "Barrier strategy"): with the
    // LDLᵀ, on the seven examples 470 iterations against 667 for Ipopt's adaptive strategy, on 60
    // random three-waypoint chains 7,102 against 8,364 (57 of 60 verified either way) in 5.6 s
    // against 12.0 s; the quality-function oracle also costs extra solves per iteration.
    app->Options()->SetStringValue("mu_strategy", "monotone");
    app->Options()->SetNumericValue("mu_init", warm ? kWarmStartBarrier : kFirstBarrier);
    app->Options()->SetNumericValue("constr_viol_tol", 1e-8);
    // Minimum-time problems are flat along the weave directions; accept a point that stays
    // near-optimal for a few iterations (it is verified on the full model anyway).
    app->Options()->SetNumericValue("acceptable_tol", 1e3 * options_.tolerance);
    app->Options()->SetIntegerValue("acceptable_iter", 5);
    app->Options()->SetNumericValue("acceptable_constr_viol_tol", 1e-8);
    app->Options()->SetNumericValue("bound_relax_factor", 0.0);
    // The transcription is scaled to O(1) (mm, rad, V/cm, s); MUMPS's own scaling of every KKT
    // matrix then costs more than it gives: 26 % of MUMPS's time over the seven examples (902
    // against 1,221 ms, medians of 3 interleaved runs), optima equal or better. ipopt_options
    // can set it back (mumps_scaling 77).
    app->Options()->SetIntegerValue("mumps_scaling", 0);
    if (options_.linear_solver == Options::LinearSolver::kSparseLdlt) {
      detail::InstallKktLdltAsMa27();
      app->Options()->SetStringValue("linear_solver", "ma27");
      // MC19 (HSL) is not there to scale the system, and the NLP is scaled already.
      app->Options()->SetStringValue("linear_system_scaling", "none");
    }
    if (attempt > 0) {
      // A refinement starts next to the coarse optimum: a small fixed barrier and a small push
      // off the bounds keep it there (the adaptive barrier re-opens the problem: the obstacle
      // example's second solve on the doubled mesh took 41 iterations with it, 18 so).
      app->Options()->SetStringValue("mu_strategy", "monotone");
      app->Options()->SetNumericValue("mu_init", kRefinementBarrier);
      for (const char* push :
           {"bound_push", "bound_frac", "slack_bound_push", "slack_bound_frac"}) {
        app->Options()->SetNumericValue(push, kRefinementBoundPush);
      }
    }
    app->Options()->SetStringValue(
        "hessian_approximation",
        options_.hessian == Options::Hessian::kExact ? "exact" : "limited-memory");
    for (const auto& [name, value] : options_.ipopt_options) {
      // Ipopt's options are typed: ask its registry for the type and call that setter only (a
      // setter of the wrong type prints a complaint to stdout before failing).
      Ipopt::OptionsList& list = *app->Options();
      const Ipopt::SmartPtr<const Ipopt::RegisteredOption> registered =
          app->RegOptions()->GetOption(name);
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
    std::string check_file;
    if (options_.check_derivatives && attempt == 0) {
      check_file = (std::filesystem::temp_directory_path() /
                    ("galvaplan_derivative_check_" + std::to_string(::getpid()) + ".txt"))
                       .string();
      app->Options()->SetStringValue("derivative_test", "second-order");
      app->Options()->SetNumericValue("derivative_test_perturbation", 1e-7);
      app->Options()->SetNumericValue("derivative_test_tol", 1e-4);
      app->Options()->SetStringValue("output_file", check_file);
      app->Options()->SetIntegerValue("file_print_level", 4);
    }
    // "": never read an ipopt.opt from the working directory (Ipopt's default), which would
    // silently change the solver's behaviour with the caller's cwd.
    if (app->Initialize(std::string()) != Ipopt::Solve_Succeeded) {
      summary.termination = Termination::kSolverFailure;
      summary.message = "Ipopt failed to initialize";
      return finish();
    }
    Ipopt::SmartPtr<detail::IpoptProblem> problem = new detail::IpoptProblem(*transcription, z);
    const Ipopt::ApplicationReturnStatus status = app->OptimizeTNLP(problem);
    if (!check_file.empty()) {
      std::ifstream in(check_file);
      const std::string text((std::istreambuf_iterator<char>(in)),
                             std::istreambuf_iterator<char>());
      summary.derivative_check_passed =
          text.find("No errors detected by derivative checker") != std::string::npos;
      std::filesystem::remove(check_file);
    }
    ++summary.solves;
    summary.intervals = transcription->intervals();
    if (Ipopt::SmartPtr<Ipopt::SolveStatistics> stats = app->Statistics(); IsValid(stats)) {
      summary.iterations += stats->IterationCount();
      Ipopt::Number dual_inf, constr_viol, complementarity, kkt;
      stats->Infeasibilities(dual_inf, constr_viol, complementarity, kkt);
      summary.constraint_violation = constr_viol;
    }
    const Termination t = FromIpopt(problem->status());
    if (problem->solution().size() != transcription->num_variables()) {
      summary.termination = Termination::kSolverFailure;
      summary.message = "Ipopt returned no solution (status " + std::to_string(status) + ")";
      return finish();
    }
    z = problem->solution();
    summary.objective = problem->objective();
    result.schedule = ToSchedule(*transcription, z);
    summary.duration = result.schedule.Duration();
    if (t != Termination::kSuccess) {
      // Say why when the obstacles wall a waypoint off (checked only now: it costs a grid).
      const std::string enclosed = EnclosedWaypoint(scenario);
      if (attempt == 0 && steered) {
        steered = warm = false;
        z = detail::StraightLegsGuess(*transcription, scenario, options_.obstacle_margin);
        fallback_note = std::string("the steered guess ended in ") + TerminationName(t) +
                        "; from the straight legs: ";
        --attempt;  // the same first mesh, with the straight legs' settings
        continue;
      }
      if (attempt == 0 && !warm && !fallback_tried && enclosed.empty()) {
        fallback_tried = true;
        int rounded = 0;
        Eigen::VectorXd round = detail::StraightLegsGuess(*transcription, scenario,
                                                          options_.obstacle_margin, true, &rounded);
        if (rounded > 0) {
          // On 100 random three-waypoint chains: 4 failures from the straight legs, all four
          // solved from this one (docs/optimal_control.md); since the first leg's guess turns
          // away from a waypoint inside its turning circle, 1 of seeds 1001–1100 (was 3).
          z = std::move(round);
          fallback_note += std::string("the straight legs ended in ") + TerminationName(t) +
                           "; from the guess round the far side of " + std::to_string(rounded) +
                           " waypoint(s) inside the turning circle: ";
          --attempt;  // the same first mesh and settings again
          continue;
        }
      }
      summary.termination = t;
      summary.message = std::string("Ipopt: ") + TerminationName(t) + " (application status " +
                        std::to_string(status) + ")";
      if (!enclosed.empty()) {
        summary.termination = Termination::kInfeasible;
        summary.message = enclosed + "; " + summary.message;
      }
      result.verification = model::VerifySchedule(scenario, result.schedule);
      return finish();
    }
    result.verification = model::VerifySchedule(scenario, result.schedule);
    if (result.verification.passed) {
      summary.termination = Termination::kSuccess;
      summary.message = "converged; " + result.verification.BriefReport();
      return finish();
    }
    summary.termination = Termination::kVerificationFailed;
    summary.message = "converged, but " + result.verification.BriefReport();
    if (attempt < options_.max_refinements) {
      // Halve the intervals whose local error exceeds the tolerance (mesh_refinement.hpp).
      const std::vector<double> errors =
          detail::IntervalErrors(*transcription, z, scenario, options_.kink_smoothing);
      const double tolerance =
          detail::IntervalErrorTolerance(scenario, options_, transcription->MaxIntervalsPerLeg());
      int split = 0;
      auto finer = std::make_unique<detail::Transcription>(
          scenario, options_, detail::RefinedFractions(*transcription, errors, tolerance, &split));
      z = detail::Refine(*transcription, z, *finer);
      transcription = std::move(finer);
    }
  }
  return finish();
}

}  // namespace galvaplan::optimal_control
