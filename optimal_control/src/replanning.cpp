// The re-planning problem; what it keeps and how it warm-starts is at the top of replanning.hpp.
#include "galvaplan/optimal_control/replanning.hpp"

#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>

#include <chrono>
#include <cmath>
#include <exception>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <system_error>
#include <thread>

#include "initial_guess.hpp"
#include "ipopt_options.hpp"
#include "ipopt_problem.hpp"
#include "steered_guess.hpp"
#include "transcription.hpp"

namespace galvaplan::optimal_control {

using Termination = ReplanningProblem::Summary::Termination;
using Clock = std::chrono::steady_clock;

namespace {

// One problem structure: its transcription, its Ipopt application and the TNLP that joins them,
// and, for the concurrent second solve round an obstacle (Options::concurrent_sides), a twin of
// the same structure built on first use.
struct Structure {
  std::unique_ptr<detail::Transcription> transcription;
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app;
  Ipopt::SmartPtr<detail::IpoptProblem> problem;
  std::unique_ptr<Structure> twin;
};

Structure BuildStructure(const model::Scenario& s, const CollocationSolver::Options& copt) {
  Structure built;
  built.transcription = std::make_unique<detail::Transcription>(s, copt, copt.intervals_per_leg);
  built.app = IpoptApplicationFactory();
  built.problem = new detail::IpoptProblem(*built.transcription, Eigen::VectorXd());
  return built;
}

// The previous solution, for the warm start.
struct Previous {
  double time = 0.0;
  model::FieldSchedule schedule;
};

// `schedule` from `offset` on, with times shifted to start at 0 (empty when nothing is left).
model::FieldSchedule ShiftedBy(const model::FieldSchedule& schedule, double offset) {
  if (schedule.empty() || !(offset < schedule.Duration())) return {};
  std::vector<model::FieldSchedule::Row> rows;
  rows.push_back({0.0, schedule.FieldAt(std::max(0.0, offset))});
  for (const model::FieldSchedule::Row& row : schedule.rows()) {
    if (row.time > offset) rows.push_back({row.time - offset, row.field});
  }
  if (rows.size() < 2) return {};
  return model::FieldSchedule(std::move(rows));
}

}  // namespace

struct ReplanningProblem::Impl {
  model::Scenario base;
  Options options;
  std::vector<Structure> structures;
  std::optional<Previous> previous;  // the last successful solve
  std::optional<Previous> seed;      // the plan given to Seed
};

std::string ReplanningProblem::Options::ValidationError() const {
  if (!(std::isfinite(warm_start_capture) && warm_start_capture >= 0.0)) {
    return "warm_start_capture must be finite and >= 0 [m]";
  }
  return collocation.ValidationError();
}

const char* TerminationName(Termination termination) {
  switch (termination) {
    case Termination::kSuccess:
      return "success";
    case Termination::kVerificationFailed:
      return "verification_failed";
    case Termination::kIterationLimit:
      return "iteration_limit";
    case Termination::kDeadline:
      return "deadline";
    case Termination::kCancelled:
      return "cancelled";
    case Termination::kInfeasible:
      return "infeasible";
    case Termination::kSolverFailure:
      return "solver_failure";
    case Termination::kInvalidProblem:
      return "invalid_problem";
  }
  return "unknown";
}

std::string ReplanningProblem::Summary::BriefReport() const {
  std::ostringstream os;
  os.precision(4);
  os << "re-plan: " << TerminationName(termination) << ", " << legs << " waypoint(s), "
     << iterations << " Ipopt iterations, " << solve_time * 1e3 << " ms"
     << (warm_started ? ", warm-started" : ", from the default guess")
     << (built ? ", structure built" : "");
  return os.str();
}

std::string ReplanningProblem::Summary::FullReport() const {
  return BriefReport() + "\n  message: " + message + "\n";
}

ReplanningProblem::ReplanningProblem(const model::Scenario& scenario, Options options)
    : impl_(std::make_unique<Impl>()) {
  scenario.Validate();
  if (const std::string e = options.ValidationError(); !e.empty()) {
    throw std::invalid_argument("ReplanningProblem::Options: " + e);
  }
  impl_->base = scenario;
  impl_->options = std::move(options);
}

ReplanningProblem::ReplanningProblem(const model::Scenario& scenario)
    : ReplanningProblem(scenario, Options{}) {}

ReplanningProblem::~ReplanningProblem() = default;

ReplanningProblem::Result ReplanningProblem::Solve(const StartState& start,
                                                   const std::vector<model::Waypoint>& waypoints) {
  return Solve(start, waypoints, Budget{});
}

void ReplanningProblem::Reset() {
  impl_->previous.reset();
  impl_->seed.reset();
}

void ReplanningProblem::Seed(double time, const model::FieldSchedule& schedule) {
  if (!std::isfinite(time))
    throw std::invalid_argument("ReplanningProblem::Seed: time must be finite");
  impl_->seed = Previous{time, schedule};
  impl_->previous.reset();
}

int ReplanningProblem::structures() const {
  return static_cast<int>(impl_->structures.size());
}

ReplanningProblem::Result ReplanningProblem::Solve(const StartState& start,
                                                   const std::vector<model::Waypoint>& waypoints,
                                                   const Budget& budget) {
  if (budget.max_iterations < 1) {
    throw std::invalid_argument("ReplanningProblem::Budget: max_iterations must be >= 1");
  }
  if (budget.wall_time && !(std::isfinite(*budget.wall_time) && *budget.wall_time >= 0.0)) {
    throw std::invalid_argument("ReplanningProblem::Budget: wall_time must be finite and >= 0");
  }
  const auto t0 = Clock::now();
  Result result;
  Summary& summary = result.summary;
  summary.legs = static_cast<int>(waypoints.size());
  auto finish = [&]() -> Result& {
    summary.solve_time = std::chrono::duration<double>(Clock::now() - t0).count();
    return result;
  };

  // The problem of this solve: the base world from `start` through `waypoints`.
  model::Scenario s = impl_->base;
  s.start = start.pose;
  s.start.heading = std::remainder(start.pose.heading, 2.0 * std::numbers::pi);
  s.start_field = start.field;
  s.start_acting_field = start.acting_field;
  s.planned_sway = start.sway;
  if (start.cell) s.cell = *start.cell;
  s.waypoints = waypoints;
  if (impl_->base.max_duration) s.max_duration = *impl_->base.max_duration - start.time;
  if (!std::isfinite(start.time)) {
    summary.termination = Termination::kInvalidProblem;
    summary.message = "the start time must be finite";
    return finish();
  }
  if (const auto problems = s.Problems(); !problems.empty()) {
    summary.termination = Termination::kInvalidProblem;
    summary.message = problems.front().key + ": " + problems.front().message;
    return finish();
  }
  // The structure: found, or built once.
  const CollocationSolver::Options& copt = impl_->options.collocation;
  Structure* structure = nullptr;
  for (Structure& candidate : impl_->structures) {
    if (candidate.transcription->SameStructure(s)) {
      structure = &candidate;
      break;
    }
  }
  if (structure == nullptr) {
    impl_->structures.push_back(BuildStructure(s, copt));
    structure = &impl_->structures.back();
    summary.built = true;
  } else {
    structure->transcription->SetRoute(s);
  }
  const detail::Transcription& t = *structure->transcription;

  // The guess: the previous solution shifted to this start, else the default guess.
  Eigen::VectorXd z;
  bool from_schedule = false;  // a guess that obeys the dynamics: the small first barrier
  // Of the previous solve and the seed, shifted to this start, the one that reaches more of the
  // window's waypoints when re-simulated from here (the previous solve on a tie).
  int covered = 0;
  for (const std::optional<Previous>* candidate : {&impl_->previous, &impl_->seed}) {
    if (!candidate->has_value()) continue;
    const model::FieldSchedule shifted =
        ShiftedBy((*candidate)->schedule, start.time - (*candidate)->time);
    if (shifted.empty()) continue;
    Eigen::VectorXd guess;
    const int legs = detail::ContinuationGuess(t, s, shifted, copt.obstacle_margin, guess,
                                               impl_->options.warm_start_capture);
    if (legs > covered) {
      covered = legs;
      z = std::move(guess);
    }
  }
  summary.warm_started = covered > 0;
  if (!summary.warm_started) {
    std::optional<model::FieldSchedule> law =
        copt.initial_guess == CollocationSolver::Options::InitialGuess::kSteered
            ? detail::SteeredSchedule(s, copt.waypoint_margin, copt.obstacle_margin,
                                      copt.chamber_margin)
            : std::nullopt;
    if (law && s.start_field) {
      law = detail::RampFrom(*law, *s.start_field, s.field.max_rate.value_or(0.0));
    }
    from_schedule = law && detail::ScheduleGuess(t, s, *law, z);
    if (!from_schedule) z = detail::StraightLegsGuess(t, s, copt.obstacle_margin);
  }
  from_schedule = from_schedule || summary.warm_started;
  // The side the guess takes round the first leg's obstacle (0: no choice of side).
  const int side =
      impl_->options.try_other_side ? detail::FirstLegSide(t, s, z, copt.obstacle_margin) : 0;

  // One solve on structure `on` from guess `z`, within what is left of the budget, verified.
  // Touches nothing but `on` and `out`: the two sides' solves may run at once.
  auto solve_from = [&](Structure& on, Eigen::VectorXd guess, bool dynamic_guess, Result& out) {
    Summary& sum = out.summary;
    const detail::Transcription& on_t = *on.transcription;
    detail::PinStartField(on_t, s, guess);
    Ipopt::IpoptApplication& app = *on.app;
    detail::ConfigureIpopt(app, copt, dynamic_guess, /*refinement=*/false);
    app.Options()->SetIntegerValue("max_iter", budget.max_iterations);
    if (app.Initialize(std::string()) != Ipopt::Solve_Succeeded) {
      sum.termination = Termination::kSolverFailure;
      sum.message = "Ipopt failed to initialize";
      return;
    }
    detail::IpoptProblem& problem = *on.problem;
    problem.SetStart(std::move(guess));
    bool deadline_hit = false, cancelled = false;
    problem.keep_going = [&] {
      if (budget.cancel && budget.cancel->load(std::memory_order_relaxed)) {
        cancelled = true;
        return false;
      }
      if (budget.wall_time &&
          std::chrono::duration<double>(Clock::now() - t0).count() > *budget.wall_time) {
        deadline_hit = true;
        return false;
      }
      return true;
    };
    const Ipopt::ApplicationReturnStatus status = app.OptimizeTNLP(on.problem);
    problem.keep_going = nullptr;
    if (Ipopt::SmartPtr<Ipopt::SolveStatistics> stats = app.Statistics(); IsValid(stats)) {
      sum.iterations = stats->IterationCount();
    }
    if (problem.solution().size() != on_t.num_variables()) {
      sum.termination = Termination::kSolverFailure;
      sum.message = "Ipopt returned no solution (status " + std::to_string(status) + ")";
      return;
    }
    out.schedule = detail::ToSchedule(on_t, problem.solution());
    sum.objective = problem.objective();
    if (cancelled || deadline_hit) {
      sum.termination = cancelled ? Termination::kCancelled : Termination::kDeadline;
      sum.message = cancelled ? "cancelled" : "stopped at the wall-clock deadline";
      return;
    }
    switch (detail::FromIpopt(problem.status())) {
      case CollocationSolver::Summary::Termination::kSuccess:
        break;
      case CollocationSolver::Summary::Termination::kIterationLimit:
        sum.termination = Termination::kIterationLimit;
        sum.message =
            "stopped at the iteration cap (" + std::to_string(budget.max_iterations) + ")";
        return;
      case CollocationSolver::Summary::Termination::kInfeasible:
        sum.termination = Termination::kInfeasible;
        sum.message = "Ipopt: locally infeasible";
        return;
      default:
        sum.termination = Termination::kSolverFailure;
        sum.message = "Ipopt: application status " + std::to_string(status);
        return;
    }
    if (impl_->options.verify) {
      out.verification = model::VerifySchedule(s, out.schedule);
      if (!out.verification.passed) {
        sum.termination = Termination::kVerificationFailed;
        sum.message = "converged, but " + out.verification.BriefReport();
        return;
      }
    }
    sum.termination = Termination::kSuccess;
    sum.message = "converged" + (impl_->options.verify ? "; " + out.verification.BriefReport()
                                                       : std::string(" (not verified)"));
  };
  // The other way round the first obstacle, when asked (Options::try_other_side): the plan of
  // the lower objective wins. Concurrently (Options::concurrent_sides) on the structure's twin.
  Result other;
  other.summary.legs = summary.legs;
  bool concurrent = side != 0 && impl_->options.concurrent_sides;
  std::thread second;
  // Joined on every way out, an exception from the first solve included.
  struct JoinOnExit {
    std::thread& thread;
    ~JoinOnExit() {
      if (thread.joinable()) thread.join();
    }
  } join_on_exit{second};
  if (concurrent) {
    if (!structure->twin) {
      structure->twin = std::make_unique<Structure>(BuildStructure(s, copt));
    } else {
      structure->twin->transcription->SetRoute(s);
    }
    try {
      second = std::thread([&, guess = detail::StraightLegsGuess(t, s, copt.obstacle_margin, false,
                                                                 nullptr, -side)]() mutable {
        try {
          solve_from(*structure->twin, std::move(guess), /*dynamic_guess=*/false, other);
        } catch (const std::exception& e) {
          other.summary.termination = Termination::kSolverFailure;
          other.summary.message = std::string("the second solve failed: ") + e.what();
        }
      });
    } catch (const std::system_error&) {
      concurrent = false;  // no thread to be had: the second solve after the first
    }
  }
  solve_from(*structure, std::move(z), from_schedule, result);
  if (concurrent) second.join();
  const bool stopped = summary.termination == Termination::kCancelled ||
                       (!concurrent && summary.termination == Termination::kDeadline);
  if (side != 0 && !stopped) {
    if (!concurrent) {
      solve_from(*structure,
                 detail::StraightLegsGuess(t, s, copt.obstacle_margin, false, nullptr, -side),
                 /*dynamic_guess=*/false, other);
    }
    const int iterations = summary.iterations + other.summary.iterations;
    const bool better = other.summary.IsSuccess() &&
                        (!summary.IsSuccess() || other.summary.objective < summary.objective);
    if (better) {
      other.summary.warm_started = false;
      other.summary.built = summary.built;
      other.summary.other_side = true;
      result = std::move(other);
    }
    summary.iterations = iterations;
    summary.other_side_tried = true;
    summary.other_side_concurrent = concurrent;
  }
  if (!summary.IsSuccess()) return finish();
  impl_->previous = Previous{start.time, result.schedule};
  return finish();
}

}  // namespace galvaplan::optimal_control
