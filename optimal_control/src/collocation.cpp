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
#include "ipopt_options.hpp"
#include "ipopt_problem.hpp"
#include "kkt_ldlt.hpp"
#include "mesh_refinement.hpp"
#include "steered_guess.hpp"
#include "transcription.hpp"

namespace galvaplan::optimal_control {
namespace {

using Termination = CollocationSolver::Summary::Termination;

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
  for (std::size_t i = 0; i < attempts.size(); ++i) {
    const Attempt& a = attempts[i];
    os << "  solve " << i + 1 << ": from " << a.guess << ", " << a.intervals << " intervals, "
       << a.iterations << " iterations, " << TerminationName(a.termination) << ", " << a.time
       << " s";
    if (a.kkt_factorizations > 0) {
      os << ", " << a.kkt_factorizations << " KKT factorizations (" << a.kkt_fallbacks
         << " by MUMPS)";
    }
    os << "\n";
  }
  return os.str();
}

namespace {

// One Ipopt solve of `transcription` from `z`: the solver's side of an attempt.
struct IpoptRun {
  bool initialized = false;
  Ipopt::ApplicationReturnStatus status = Ipopt::Internal_Error;
  CollocationSolver::Summary::Termination termination =
      CollocationSolver::Summary::Termination::kSolverFailure;
  Eigen::VectorXd solution;  // empty when Ipopt returned none
  double objective = 0.0;
  int iterations = 0;
  double constraint_violation = 0.0;
  std::optional<bool> derivative_check_passed;
  double time = 0.0;
  int kkt_factorizations = 0;  // by galvaplan's KKT solver (none with MUMPS alone)
  int kkt_fallbacks = 0;
};

IpoptRun RunIpopt(const CollocationSolver::Options& options, detail::Transcription& transcription,
                  const Eigen::VectorXd& z, bool warm, bool refined, bool check_derivatives) {
  const auto t0 = std::chrono::steady_clock::now();
  IpoptRun run;
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  detail::ConfigureIpopt(*app, options, warm, refined);
  std::string check_file;
  if (check_derivatives) {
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
  if (app->Initialize(std::string()) != Ipopt::Solve_Succeeded) return run;
  run.initialized = true;
  Ipopt::SmartPtr<detail::IpoptProblem> problem = new detail::IpoptProblem(transcription, z);
  const detail::KktCounts before = detail::ThreadKktCounts();
  run.status = app->OptimizeTNLP(problem);
  const detail::KktCounts after = detail::ThreadKktCounts();
  run.kkt_fallbacks = static_cast<int>(after.mumps_after_pivot - before.mumps_after_pivot +
                                       after.mumps_after_request - before.mumps_after_request);
  run.kkt_factorizations =
      static_cast<int>(after.ldlt - before.ldlt + after.ldlt_second_regularization -
                       before.ldlt_second_regularization) +
      run.kkt_fallbacks;
  if (!check_file.empty()) {
    std::ifstream in(check_file);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    run.derivative_check_passed =
        text.find("No errors detected by derivative checker") != std::string::npos;
    std::filesystem::remove(check_file);
  }
  if (Ipopt::SmartPtr<Ipopt::SolveStatistics> stats = app->Statistics(); IsValid(stats)) {
    run.iterations = stats->IterationCount();
    Ipopt::Number dual_inf, constr_viol, complementarity, kkt;
    stats->Infeasibilities(dual_inf, constr_viol, complementarity, kkt);
    run.constraint_violation = constr_viol;
  }
  run.termination = detail::FromIpopt(problem->status());
  if (problem->solution().size() == transcription.num_variables()) {
    run.solution = problem->solution();
    run.objective = problem->objective();
  }
  run.time = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return run;
}

}  // namespace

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
  auto transcription =
      std::make_unique<detail::Transcription>(scenario, options_, options_.intervals_per_leg);
  Eigen::VectorXd z;
  // A warm start that reaches only the first waypoints (the rest of a previous solution) is
  // continued by straight legs.
  bool warm = warm_start && detail::ContinuationGuess(*transcription, scenario, *warm_start,
                                                      options_.obstacle_margin, z) > 0;
  // The steered guess is a simulated schedule like a warm start (the same small barrier); when
  // the law gives way (a wall, an obstacle, a loop, a miss), or the first solve from it fails,
  // the straight legs take over.
  bool steered = false;
  if (!warm && options_.initial_guess == Options::InitialGuess::kSteered) {
    std::string why;
    std::optional<model::FieldSchedule> law =
        detail::SteeredSchedule(scenario, options_.waypoint_margin, options_.obstacle_margin,
                                options_.chamber_margin, &why);
    // A schedule that continues another starts from the field it was given: the law's first
    // field is reached within the rate limit, and the guess is re-simulated from there.
    if (law && scenario.start_field) {
      law = detail::RampFrom(*law, *scenario.start_field, scenario.field.max_rate.value_or(0.0));
    }
    steered = law && detail::ScheduleGuess(*transcription, scenario, *law, z);
    warm = steered;
    if (!steered) {
      fallback_note = "no steered guess (" +
                      (law ? std::string("its re-simulation misses a waypoint") : why) +
                      "); from the straight legs: ";
    }
  }
  if (!warm) z = detail::StraightLegsGuess(*transcription, scenario, options_.obstacle_margin);
  detail::PinStartField(*transcription, scenario, z);

  // The fallback guess, tried once when the first solve from the straight legs fails: legs to a
  // waypoint inside the tightest turning circle on its side go round the other side first.
  bool fallback_tried = false;
  std::string guess = warm_start && warm && !steered ? "warm start"
                      : steered                      ? "steered"
                                                     : "straight legs";
  for (int attempt = 0; attempt <= options_.max_refinements; ++attempt) {
    const IpoptRun run = RunIpopt(options_, *transcription, z, warm, attempt > 0,
                                  options_.check_derivatives && attempt == 0);
    if (!run.initialized) {
      summary.termination = Termination::kSolverFailure;
      summary.message = "Ipopt failed to initialize";
      return finish();
    }
    if (run.derivative_check_passed) summary.derivative_check_passed = run.derivative_check_passed;
    ++summary.solves;
    summary.intervals = transcription->intervals();
    summary.iterations += run.iterations;
    summary.constraint_violation = run.constraint_violation;
    summary.attempts.push_back({attempt > 0 ? "refined" : guess, summary.intervals, run.iterations,
                                run.termination, run.time, run.kkt_factorizations,
                                run.kkt_fallbacks});
    summary.kkt_factorizations += run.kkt_factorizations;
    summary.kkt_fallbacks += run.kkt_fallbacks;
    const Termination t = run.termination;
    const Ipopt::ApplicationReturnStatus status = run.status;
    if (run.solution.size() == 0) {
      summary.termination = Termination::kSolverFailure;
      summary.message = "Ipopt returned no solution (status " + std::to_string(status) + ")";
      return finish();
    }
    z = run.solution;
    summary.objective = run.objective;
    result.schedule = detail::ToSchedule(*transcription, z);
    summary.duration = result.schedule.Duration();
    if (t != Termination::kSuccess) {
      // Say why when the obstacles wall a waypoint off (checked only now: it costs a grid).
      const std::string enclosed = EnclosedWaypoint(scenario);
      if (attempt == 0 && steered) {
        steered = warm = false;
        guess = "straight legs";
        z = detail::StraightLegsGuess(*transcription, scenario, options_.obstacle_margin);
        detail::PinStartField(*transcription, scenario, z);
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
          // On 100 random three-waypoint chains (seeds 1001–1100) the fallback is needed once,
          // the first leg's guess turning away from a waypoint inside its turning circle.
          z = std::move(round);
          guess = "round the far side";
          detail::PinStartField(*transcription, scenario, z);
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
