#include "galvaplan/planners/pipeline.hpp"

#include "galvaplan/model/units.hpp"

#include <chrono>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace galvaplan::planners {
namespace {

using Clock = std::chrono::steady_clock;

}  // namespace

const char* MethodName(Method method) {
  switch (method) {
    case Method::kCollocation:
      return "collocation";
    case Method::kOmpl:
      return "ompl";
    case Method::kOmplCollocation:
      return "ompl+collocation";
  }
  return "unknown";
}

bool ParseMethod(const std::string& name, Method* method) {
  for (Method m : {Method::kCollocation, Method::kOmpl, Method::kOmplCollocation}) {
    if (name == MethodName(m)) {
      *method = m;
      return true;
    }
  }
  return false;
}

std::string PlanOptions::ValidationError() const {
  if (std::string e = kinodynamic.ValidationError(); !e.empty()) return "kinodynamic." + e;
  if (std::string e = collocation.ValidationError(); !e.empty()) return "collocation." + e;
  return {};
}

void PlanOptions::Validate() const {
  const std::string e = ValidationError();
  if (!e.empty()) throw std::invalid_argument("PlanOptions: " + e);
}

std::string PlanSummary::BriefReport() const {
  std::ostringstream os;
  os.precision(4);
  os << MethodName(method) << ": " << (IsSuccess() ? "success" : "failure") << ", duration "
     << duration << " s, objective " << objective << ", " << solve_time * 1e3 << " ms";
  if (!chosen.empty()) os << " (" << chosen << ")";
  return os.str();
}

std::string PlanSummary::FullReport() const {
  std::ostringstream os;
  os << BriefReport() << "\n  message: " << message << "\n";
  if (kinodynamic) os << kinodynamic->FullReport();
  if (collocation) os << collocation->FullReport();
  return os.str();
}

double ScheduleObjective(const model::Scenario& scenario, const model::FieldSchedule& schedule) {
  if (scenario.objective == model::Objective::kMinTime) return schedule.Duration();
  // ∫|a + s(b − a)|² dt over a linear segment = Δt (|a|² + a·b + |b|²) / 3.
  double energy = 0.0;
  const auto& rows = schedule.rows();
  for (std::size_t i = 0; i + 1 < rows.size(); ++i) {
    const double dt = rows[i + 1].time - rows[i].time;
    const model::FieldVector a = rows[i].field / model::units::kVoltsPerMetrePerVoltPerCentimetre;
    const model::FieldVector b =
        rows[i + 1].field / model::units::kVoltsPerMetrePerVoltPerCentimetre;
    energy += dt * (a.squaredNorm() + a.dot(b) + b.squaredNorm()) / 3.0;
  }
  return energy;
}

PlanResult Plan(const model::Scenario& scenario, const PlanOptions& options) {
  options.Validate();
  scenario.Validate();
  const auto start = Clock::now();
  PlanResult result;
  PlanSummary& s = result.summary;
  s.method = options.method;
  auto finish = [&]() -> PlanResult& {
    s.solve_time = std::chrono::duration<double>(Clock::now() - start).count();
    if (s.IsSuccess()) {
      s.duration = result.schedule.Duration();
      s.objective = ScheduleObjective(scenario, result.schedule);
    } else {
      result.schedule = {};
    }
    return result;
  };

  std::optional<KinodynamicPlanner::Result> planned;
  if (options.method != Method::kCollocation) {
    planned = KinodynamicPlanner(options.kinodynamic).Plan(scenario);
    s.kinodynamic = planned->summary;
    s.iterations += static_cast<int>(planned->summary.tree_states);
    if (!planned->summary.IsSuccess()) {
      s.message = "ompl: " + planned->summary.message;
      result.verification = planned->verification;
      return finish();
    }
    if (options.method == Method::kOmpl) {
      s.termination = PlanSummary::Termination::kSuccess;
      s.message = "ompl: " + planned->summary.message;
      result.schedule = planned->schedule;
      result.verification = planned->verification;
      return finish();
    }
  }

  const optimal_control::CollocationSolver solver(options.collocation);
  auto solved = solver.Solve(scenario, planned ? &planned->schedule : nullptr);
  s.collocation = solved.summary;
  s.iterations += solved.summary.iterations;
  if (!planned) {
    result.verification = solved.verification;
    s.message = "collocation: " + solved.summary.message;
    if (solved.summary.IsSuccess()) {
      s.termination = PlanSummary::Termination::kSuccess;
      result.schedule = std::move(solved.schedule);
    }
    return finish();
  }

  // ompl+collocation: the best verified of the warm-started solve, a solve from the default
  // guess (so the pipeline is never worse than collocation alone: a warm start from a loopy
  // planner path can end in a loopy local optimum) and the planner's own schedule.
  auto cold = solver.Solve(scenario);
  s.iterations += cold.summary.iterations;
  s.termination = PlanSummary::Termination::kSuccess;
  struct Candidate {
    const char* name;
    const model::FieldSchedule* schedule;
    const model::VerificationReport* verification;
    double objective;
  };
  std::vector<Candidate> candidates;
  candidates.push_back({"the OMPL schedule", &planned->schedule, &planned->verification,
                        ScheduleObjective(scenario, planned->schedule)});
  if (solved.summary.IsSuccess()) {
    candidates.push_back({"the warm-started collocation", &solved.schedule, &solved.verification,
                          ScheduleObjective(scenario, solved.schedule)});
  }
  if (cold.summary.IsSuccess()) {
    candidates.push_back({"the collocation from the default guess", &cold.schedule,
                          &cold.verification, ScheduleObjective(scenario, cold.schedule)});
  }
  const Candidate* best = &candidates.front();
  for (const auto& c : candidates) {
    if (c.objective < best->objective) best = &c;
  }
  s.kept_planner_schedule = best == &candidates.front();
  s.chosen = best->name;
  std::ostringstream os;
  os.precision(5);
  os << "chose " << best->name << " (objective " << best->objective << "; warm-started: "
     << (solved.summary.IsSuccess() ? std::to_string(ScheduleObjective(scenario, solved.schedule))
                                    : std::string(TerminationName(solved.summary.termination)))
     << ", default guess: "
     << (cold.summary.IsSuccess() ? std::to_string(ScheduleObjective(scenario, cold.schedule))
                                  : std::string(TerminationName(cold.summary.termination)))
     << ", OMPL: " << candidates.front().objective << ")";
  s.message = os.str();
  result.verification = *best->verification;
  result.schedule = *best->schedule;
  return finish();
}

}  // namespace galvaplan::planners
