#include "galvaplan/planners/pipeline.hpp"

#include "galvaplan/model/integrators.hpp"
#include "galvaplan/model/obstacle_index.hpp"
#include "galvaplan/model/route_judge.hpp"
#include "galvaplan/model/units.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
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
  if (horizon_waypoints < 0 || horizon_waypoints == 1 || horizon_waypoints > 10000) {
    return "horizon_waypoints must be 0 (the whole route) or in [2, 10000]";
  }
  if (commit_waypoints < 0 || (horizon_waypoints > 0 && commit_waypoints >= horizon_waypoints)) {
    return "commit_waypoints must be 0 (horizon_waypoints - 2) or in [1, horizon_waypoints - 1]";
  }
  if (whole_route_waypoints < 0) return "whole_route_waypoints must be >= 0";
  if (max_whole_route_waypoints < 1) return "max_whole_route_waypoints must be >= 1";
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

namespace {

// The whole route in one problem, by options.method; `warm` (collocation only) seeds the solve.
PlanResult PlanWhole(const model::Scenario& scenario, const PlanOptions& options,
                     const model::FieldSchedule* warm = nullptr) {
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

  s.windows = 1;
  if (static_cast<int>(scenario.waypoints.size()) > options.max_whole_route_waypoints) {
    s.message = "the route has " + std::to_string(scenario.waypoints.size()) +
                " waypoints, more than one problem may hold (max_whole_route_waypoints = " +
                std::to_string(options.max_whole_route_waypoints) +
                "); plan it in windows (horizon_waypoints, --horizon-waypoints K)";
    return finish();
  }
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
  auto solved = solver.Solve(scenario, planned ? &planned->schedule : warm);
  if (!planned && warm && !solved.summary.IsSuccess()) {
    // The warm start led nowhere: from the default guess.
    const int spent = solved.summary.iterations;
    solved = solver.Solve(scenario);
    solved.summary.iterations += spent;
  }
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

// How far beyond a window's waypoints its obstacles are looked for [m]: half the window's
// extent, at least 1 mm (a path seldom strays further than that from its waypoints' hull).
double WindowReach(const Eigen::Vector2d& lo, const Eigen::Vector2d& hi) {
  return std::max(1e-3, 0.5 * (hi - lo).maxCoeff());
}

// The receding-window plan of a route longer than one window (pipeline.hpp).
PlanResult PlanWindowed(const model::Scenario& scenario, const PlanOptions& options) {
  const auto start = Clock::now();
  PlanResult result;
  PlanSummary& s = result.summary;
  s.method = options.method;
  const int n = static_cast<int>(scenario.waypoints.size());
  const int horizon = options.horizon_waypoints;
  const int commit =
      options.commit_waypoints > 0 ? options.commit_waypoints : std::max(1, horizon - 2);
  const model::ObstacleIndex obstacles(scenario.obstacles);
  PlanOptions whole = options;
  whole.horizon_waypoints = 0;

  model::Scenario window = scenario;  // its cell, bounds, chamber, objective
  window.obstacles.clear();
  std::vector<model::FieldSchedule::Row> rows;
  model::FieldSchedule rest;  // the previous window's schedule after its cut, from 0
  // The cell on the full model, as verification will see it, at the current window's start.
  const model::ExponentialIntegrator cell(model::FullDynamics(scenario.cell), {1e-3});
  model::FullDynamics::State cell_state = model::InitialFullState(scenario);
  double elapsed = 0.0;
  int next = 0;
  // The window of waypoints [next, next + k) from the current start.
  auto build_window = [&](int k) {
    window.waypoints.assign(scenario.waypoints.begin() + next,
                            scenario.waypoints.begin() + next + k);
    Eigen::Vector2d lo(window.start.x, window.start.y), hi = lo;
    for (const model::Waypoint& w : window.waypoints) {
      lo = lo.cwiseMin(w.position);
      hi = hi.cwiseMax(w.position);
    }
    window.obstacles.clear();
    for (std::size_t i : obstacles.InBox(lo, hi, WindowReach(lo, hi)))
      window.obstacles.push_back(scenario.obstacles[i]);
  };
  while (next < n) {
    if (scenario.max_duration) {
      window.max_duration = *scenario.max_duration - elapsed;
      if (!(*window.max_duration > 0.0)) {
        s.message = "max_duration_s is spent before waypoint " + std::to_string(next);
        break;
      }
    }
    // The full window, seeded by the previous window's unkept legs (collocation: the rest of
    // its solution), then from the default guess; when it fails, shorter windows (an easier
    // problem: fewer legs to fit at once), and last the sampling planner's way through.
    int k = std::min(horizon, n - next);
    PlanResult part;
    for (;; --k) {
      build_window(k);
      part = PlanWhole(window, whole, rest.empty() ? nullptr : &rest);
      ++s.windows;
      s.iterations += part.summary.iterations;
      if (part.summary.IsSuccess() || k == 1) break;
    }
    if (!part.summary.IsSuccess() && options.method == Method::kCollocation) {
      k = std::min(horizon, n - next);
      build_window(k);
      PlanOptions sampled = whole;
      sampled.method = Method::kOmplCollocation;
      part = PlanWhole(window, sampled);
      ++s.windows;
      s.iterations += part.summary.iterations;
    }
    if (!part.summary.IsSuccess()) {
      s.message = "the window of waypoints " + std::to_string(next) + "-" +
                  std::to_string(next + std::min(horizon, n - next) - 1) +
                  " failed: " + part.summary.message;
      result.verification = part.verification;
      break;
    }
    const bool last = next + k == n;
    const int commit_here = last ? k : std::min(commit, std::max(1, k - 1));
    // Keep the window's first `commit` legs: up to where the cell, simulated on the full model
    // from where the kept legs so far left it, enters the disc of waypoint next + commit − 1.
    // The next window starts from that full-model state: over a long route the full model's
    // small lag behind the overdamped one (≲ 0.5 µm, verification.hpp) would otherwise add up
    // window after window (a 1000-waypoint walk drifted out of waypoint 525's disc so).
    double cut = part.schedule.Duration();
    model::Pose end;
    if (!last) {
      const std::vector<model::Waypoint> kept(window.waypoints.begin(),
                                              window.waypoints.begin() + commit_here);
      model::SimulationOptions so;
      so.duration = part.schedule.Duration();
      so.output_interval = 1e-3;
      const auto path = cell.Simulate(cell_state, part.schedule, so);
      model::WaypointSequence sequence(kept);
      for (std::size_t i = 0; i < path.times.size() && !sequence.Complete(); ++i)
        sequence.Add(path.times[i], model::PoseOf(path.states[i]));
      if (!sequence.Complete()) {
        s.message = "the window of waypoints " + std::to_string(next) + "-" +
                    std::to_string(next + k - 1) + ": the full model under its schedule misses " +
                    "waypoint " + std::to_string(next + sequence.next());
        break;
      }
      cut = sequence.results().back().time;
      // The state at the cut, exactly: the next window starts there.
      model::SimulationOptions to_cut;
      to_cut.duration = cut;
      cell_state = cell.Simulate(cell_state, part.schedule, to_cut).final_state;
      end = model::PoseOf(cell_state);
      end.heading = std::remainder(end.heading, 2.0 * std::numbers::pi);
    }
    for (const model::FieldSchedule::Row& row : part.schedule.rows()) {
      if (row.time >= cut) break;
      if (!rows.empty() && row.time == 0.0) continue;  // the join: the same field as the last row
      rows.push_back({elapsed + row.time, row.field});
    }
    rows.push_back({elapsed + cut, part.schedule.FieldAt(cut)});
    if (last) {
      next = n;
      break;
    }
    window.start = end;
    window.start_field = part.schedule.FieldAt(cut);
    std::vector<model::FieldSchedule::Row> after;
    after.push_back({0.0, part.schedule.FieldAt(cut)});
    for (const model::FieldSchedule::Row& row : part.schedule.rows()) {
      if (row.time > cut) after.push_back({row.time - cut, row.field});
    }
    rest = after.size() >= 2 ? model::FieldSchedule(std::move(after)) : model::FieldSchedule();
    elapsed += cut;
    next += commit_here;
  }
  if (next >= n && !rows.empty()) {
    result.schedule = model::FieldSchedule(std::move(rows));
    result.verification = model::VerifySchedule(scenario, result.schedule);
    if (result.verification.passed) {
      s.termination = PlanSummary::Termination::kSuccess;
      s.duration = result.schedule.Duration();
      s.objective = ScheduleObjective(scenario, result.schedule);
      s.message = std::to_string(s.windows) + " windows of " + std::to_string(horizon) +
                  " waypoints (" + std::to_string(commit) + " kept from each); " +
                  result.verification.BriefReport();
    } else {
      s.message = "the windows' schedule fails verification: " + result.verification.BriefReport();
    }
  }
  if (!s.IsSuccess()) result.schedule = {};
  s.solve_time = std::chrono::duration<double>(Clock::now() - start).count();
  return result;
}

}  // namespace

PlanResult Plan(const model::Scenario& scenario, const PlanOptions& options) {
  options.Validate();
  scenario.Validate();
  const int n = static_cast<int>(scenario.waypoints.size());
  if (options.horizon_waypoints > 0 && n > options.whole_route_waypoints &&
      n > options.horizon_waypoints) {
    return PlanWindowed(scenario, options);
  }
  return PlanWhole(scenario, options);
}

}  // namespace galvaplan::planners
