#include "galvaplan/control/receding_horizon.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

namespace galvaplan::control {
namespace {
bool PositiveFinite(double v) {
  return std::isfinite(v) && v > 0.0;
}
TrackingController::Options WithPlanCell(TrackingController::Options o,
                                         const model::CellParameters& cell, bool plan_with_lag) {
  o.plan_cell = cell;
  o.plan_with_lag = plan_with_lag;
  return o;
}

model::Scenario PlanningScenario(const model::Scenario& scenario,
                                 const RecedingHorizonController::Options& options) {
  model::Scenario s = TrackingScenario(scenario, options.reserve);
  if (options.plan_with_lag) s.planned_response_lag = scenario.plant.response_lag;
  return s;
}
}  // namespace

optimal_control::ReplanningProblem::Options ReplanningOptions() {
  optimal_control::ReplanningProblem::Options o;
  o.try_other_side = true;
  // The two sides at once: the same plans, in the longer solve's wall time (on a rig the
  // obstacle example's median re-plan; docs/performance.md).
  o.concurrent_sides = true;
  return o;
}

TrackingController::Options ReplanningTrackerOptions() {
  TrackingController::Options o;
  // Measured when chosen (seed 1, the reference condition, 200 cells): straight 99.5 % in 1.39×
  // the nominal plan → 99.0 % in 1.16×, the obstacle 99.5 % → 100 % in 1.12×, the wall 89.0 %
  // → 87.5 % in 1.25×, the zigzag 96.5 % → 97.5 %; turn90's and the U-turn's first fields turn
  // no extreme away from the route and are kept (docs/control.md, "The blind start").
  o.blind_field_along_route = true;
  // Measured when chosen (50 cells): turn90's median 1.68 → 1.63×, the U-turn's 1.58 → 1.51×,
  // the others within 1 % (docs/control.md, "The field behind the axis").
  o.follow_plans_field_side = true;
  // Measured when chosen (the same condition, 200 cells): 3 σ took the judges' disagreements
  // away — straight 198 → 200 cells, the U-turn 199 → 200, the zigzag 195 → 196, the other
  // examples the same counts and medians within 1 % (docs/control.md, the tracker's judge).
  o.judge_margin_sigmas = 3.0;
  return o;
}

TrackingReserve ReplanningReserve() {
  TrackingReserve r;
  // Measured when chosen (the receding-horizon controller, seed 1, the reference condition;
  // 50 cells of straight, turn90, the U-turn and the zigzag, 100 of the obstacle and the wall):
  // 0.25 → 0.1 took the medians from 1.83 / 1.92 / 1.72 / 1.17 / 1.38× the nominal plan to
  // 1.68 / 1.58 / 1.50 / 1.10 / 1.18× (turn90, U-turn, zigzag, obstacle, wall) with as many
  // cells through (± 1; the channel 22 of 50 against 24); 0.05 and 0 lost cells on straight and
  // at the obstacle (89–90 of 100). The tracker keeps 0.25: at 0.1 it lost 16 of 200 obstacle
  // cells (docs/control.md, "The turn reserve"). Half of the tenth as a turn-rate bound
  // (turn_rate_reserve 0.05, turn_reserve 0.05) took the simulated medians down by 1–10 % but
  // made more re-plans fail and, on a rig, solve slower (the obstacle's median re-plan 56 ms
  // against the 50 ms target): not the default (docs/control.md, "The turn-rate reserve").
  r.turn_reserve = 0.1;
  return r;
}

model::CellParameters ReplanningCell(const model::CellParameters& planning,
                                     const StateEstimate& estimate, double torque_margin) noexcept {
  return EstimatedCell(planning, estimate.speed_scale,
                       estimate.torque_scale - torque_margin * estimate.torque_scale_sigma);
}

void RecedingHorizonController::Options::Validate() const {
  auto fail = [](const std::string& what) {
    throw std::invalid_argument("receding-horizon controller: " + what);
  };
  if (!PositiveFinite(replan_period) || replan_period > 60.0) {
    fail("replan_period must be in (0, 60] s");
  }
  if (horizon_waypoints < 1 || horizon_waypoints > 50) fail("horizon_waypoints must be in [1, 50]");
  if (max_iterations < 1 || max_iterations > 100000) fail("max_iterations must be in [1, 1e5]");
  if (!(std::isfinite(latency) && latency >= 0.0)) fail("latency must be >= 0 s");
  if (!PositiveFinite(max_age)) fail("max_age must be > 0 s");
  if (!(max_delay >= 0.0)) fail("max_delay must be >= 0 s (inf: never refuse)");
  if (!PositiveFinite(deadline)) fail("deadline must be > 0 s");
  if (!(std::isfinite(torque_margin) && torque_margin >= 0.0 && torque_margin <= 10.0)) {
    fail("torque_margin must be in [0, 10] standard deviations");
  }
  if (!(std::isfinite(obstacle_torque_margin) && obstacle_torque_margin >= 0.0 &&
        obstacle_torque_margin <= 10.0)) {
    fail("obstacle_torque_margin must be in [0, 10] standard deviations");
  }
  tracking.Validate();
  reserve.Validate();
  if (const std::string e = replanning.ValidationError(); !e.empty()) fail(e);
}

RecedingHorizonController::RecedingHorizonController(const model::Scenario& scenario,
                                                     model::FieldSchedule plan,
                                                     const Options& options)
    : scenario_(scenario),
      planning_(PlanningScenario(scenario, options)),
      plan_(std::move(plan)),
      options_(options),
      tracker_(plan_, WithPlanCell(options.tracking, planning_.cell, options.plan_with_lag)),
      spare_(std::make_unique<ReferencePath>()),
      solve_time_bins_(std::make_unique<std::atomic<long>[]>(kSolveTimeBins)) {
  options_.Validate();
  problem_ = std::make_unique<optimal_control::ReplanningProblem>(planning_, options_.replanning);
  ahead_.reserve(scenario_.waypoints.size());
}

RecedingHorizonController::~RecedingHorizonController() {
  StopWorker();
}

void RecedingHorizonController::StopWorker() {
  if (!worker_.joinable()) return;
  stop_.store(true);
  wake_.notify_all();
  worker_.join();
  stop_.store(false);
}

void RecedingHorizonController::Reset(const ControlContext& context) {
  StopWorker();
  const auto& theirs = context.scenario->waypoints;
  bool same = theirs.size() == scenario_.waypoints.size();
  for (std::size_t k = 0; same && k < theirs.size(); ++k)
    same = theirs[k].position == scenario_.waypoints[k].position;
  if (!same) {
    throw std::invalid_argument(
        "receding-horizon controller: the context's waypoints are not those it was built for");
  }
  tracker_.Reset(context);
  problem_->Seed(0.0, plan_);
  feedback_lag_ = tracker_.feedback_lag();
  from_acting_ =
      options_.replan_from_acting_field && !options_.plan_with_lag && context.response_lag > 0.0;
  // A spare reference with the first plan's capacity, so the first swap does not shrink it.
  spare_->Build(planning_.cell, scenario_.start, plan_, options_.tracking.reference_step,
                options_.tracking.extension, options_.tracking.weights, nullptr, 0.0,
                model::FieldVector::Zero(), feedback_lag_);
  state_.store(kIdle);
  next_request_ = 0.0;  // the first re-plan at the first frame: the first plan assumed the start
  requested_ = installed_ = failed_ = stale_ = worse_ = 0;
  cold_started_ = iteration_limit_ = other_side_ = deadline_ = 0;
  infeasible_ = unverified_ = 0;
  for (int i = 0; i < kSolveTimeBins; ++i)
    solve_time_bins_[i] = 0;
  deferred_ = 0;
  replanned_ = false;
  swaying_asked_ = false;
  sway_ = context.sway;
  if (options_.threaded) {
    worker_ = std::thread([this] {
      while (!stop_.load()) {
        {
          std::unique_lock lock(mutex_);
          // Update makes no system call: it sets the flag and the worker looks every
          // millisecond (a request waits at most that long, against a 100 ms period).
          wake_.wait_for(lock, std::chrono::milliseconds(1),
                         [this] { return stop_.load() || state_.load() == kRequested; });
        }
        if (stop_.load()) break;
        if (state_.load(std::memory_order_acquire) == kRequested) Solve(true);
      }
    });
  }
}

RecedingHorizonController::Counters RecedingHorizonController::counters() const {
  return {requested_.load(),  installed_.load(), failed_.load(),       stale_.load(),
          worse_.load(),      deferred_.load(),  cold_started_.load(), iteration_limit_.load(),
          other_side_.load(), deadline_.load(),  infeasible_.load(),   unverified_.load()};
}

void RecedingHorizonController::AddSolveTimes(std::vector<long>& histogram) const {
  if (histogram.size() < static_cast<std::size_t>(kSolveTimeBins)) histogram.resize(kSolveTimeBins);
  for (int i = 0; i < kSolveTimeBins; ++i)
    histogram[i] += solve_time_bins_[i].load();
}

double SolveTimeQuantile(const std::vector<long>& histogram, double q) {
  ControllerTally tally;
  tally.AddSolveTimes(histogram, RecedingHorizonController::kSolveTimeBin);
  return tally.SolveTimeQuantile(q);
}

void RecedingHorizonController::Tally(ControllerTally& tally) const {
  const Counters c = counters();
  tally.Add("requested", c.requested);
  tally.Add("installed", c.installed);
  tally.Add("failed", c.failed);
  tally.Add("stale", c.stale);
  tally.Add("worse", c.worse);
  tally.Add("deferred", c.deferred);
  tally.Add("cold_started", c.cold_started);
  tally.Add("iteration_limit", c.iteration_limit);
  tally.Add("other_side", c.other_side);
  tally.Add("deadline", c.deadline);
  tally.Add("infeasible", c.infeasible);
  tally.Add("unverified", c.unverified);
  std::vector<long> solves;
  AddSolveTimes(solves);
  tally.AddSolveTimes(solves, kSolveTimeBin);
}

void RecedingHorizonController::Solve(bool threaded) noexcept {
  try {
    const auto t0 = std::chrono::steady_clock::now();
    // The request's window: next_waypoint … window_last (never empty: a request needs a
    // waypoint still to reach).
    const auto& all = planning_.waypoints;
    const auto first = static_cast<std::ptrdiff_t>(request_.next_waypoint);
    const auto last = static_cast<std::ptrdiff_t>(request_.window_last);
    ahead_.assign(all.begin() + first, all.begin() + last + 1);
    optimal_control::StartState start;
    start.pose = request_.pose;
    start.field = request_.field;
    if (planning_.planned_response_lag > 0.0) start.acting_field = request_.acting;
    start.time = request_.time;
    if (request_.swaying) start.sway = request_.sway;
    start.cell = request_.cell;
    optimal_control::ReplanningProblem::Budget budget;
    budget.max_iterations = options_.max_iterations;
    if (threaded) {
      budget.wall_time = options_.deadline;
      budget.cancel = &stop_;
    }
    const auto result = problem_->Solve(start, ahead_, budget);
    const auto bin = std::min<long>(kSolveTimeBins - 1,
                                    static_cast<long>(result.summary.solve_time / kSolveTimeBin));
    ++solve_time_bins_[std::max<long>(0, bin)];
    if (!result.summary.warm_started) ++cold_started_;
    if (!result.summary.IsSuccess()) {
      ++failed_;
      using Termination = optimal_control::ReplanningProblem::Summary::Termination;
      switch (result.summary.termination) {
        case Termination::kIterationLimit:
          ++iteration_limit_;
          break;
        case Termination::kDeadline:
          ++deadline_;
          break;
        case Termination::kInfeasible:
          ++infeasible_;
          break;
        case Termination::kVerificationFailed:
          ++unverified_;
          break;
        default:
          break;
      }
      state_.store(kIdle, std::memory_order_release);
      return;
    }
    model::SwayParameters sway = request_.sway;
    sway.noise_magnitude = 0.0;  // no allocation: the noise-free spiral
    const model::SwayPath path =
        request_.swaying ? model::SwayPath(sway, 0.0, 0) : model::SwayPath();
    spare_->Build(request_.cell, request_.pose, result.schedule, options_.tracking.reference_step,
                  options_.tracking.extension, options_.tracking.weights,
                  request_.swaying ? &path : nullptr, planning_.planned_response_lag,
                  request_.acting, feedback_lag_);
    spare_->FindArrivals(scenario_.waypoints, request_.next_waypoint);
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ready_at_ = request_.time + (threaded ? elapsed : options_.latency);
    ready_other_side_ = result.summary.other_side;
    state_.store(kReady, std::memory_order_release);
  } catch (...) {
    ++failed_;
    state_.store(kIdle, std::memory_order_release);
  }
}

void RecedingHorizonController::BackgroundWork() noexcept {
  if (!options_.threaded && state_.load() == kRequested) Solve(false);
}

FieldVector RecedingHorizonController::Update(const Measurement& m) noexcept {
  if (state_.load(std::memory_order_acquire) == kReady && m.time >= ready_at_ - 1e-12) {
    const bool late = ready_at_ - request_.time > options_.max_age + 1e-12;
    const bool passed = tracker_.next_waypoint() != request_.next_waypoint;
    // The time left to the window's last waypoint from where the cell was at the request, on
    // the followed plan (from its progress then: a late cell is not held against the offer) and
    // on the offered one. NaN — the followed plan does not get there, or it is the first plan,
    // made before the cell was seen — accepts.
    const double offered = spare_->arrival(request_.window_last);
    if (late || passed) {
      ++stale_;
    } else if (offered > request_.followed_remaining + options_.max_delay) {
      ++worse_;
    } else {
      tracker_.SwapReference(spare_);
      replanned_ = true;
      ++installed_;
      if (ready_other_side_) ++other_side_;
    }
    state_.store(kIdle, std::memory_order_release);
  }
  const FieldVector field = tracker_.Update(m);
  const StateEstimate& est = tracker_.estimator().estimate();
  // A re-plan is asked for every replan_period, when the previous one is done — and deferred
  // tick by tick while the field is outside the plans' magnitude bounds (a field the tracker
  // swings round quickly through small magnitudes): no plan could start from it.
  // Through a lag, from the acting field, its magnitude brought inside the plans' bounds (the
  // tracker leads the command to the plan's field whatever E_c is now).
  FieldVector start_field = field;
  if (from_acting_) {
    const FieldVector& acting = tracker_.acting_field();
    const double n = acting.norm();
    if (n > 0.0) {
      start_field =
          acting *
          (std::clamp(n, planning_.field.min_magnitude, planning_.field.max_magnitude) / n);
    }
  }
  const double magnitude = start_field.norm();
  // A plan with the sway is asked for as soon as the phase is known, not a period later.
  const bool sway_known = options_.plan_with_sway && sway_.has_value() &&
                          est.phase_confidence >= options_.tracking.sway_confidence;
  const bool due = (m.time >= next_request_ - 1e-12 || (sway_known && !swaying_asked_)) &&
                   state_.load(std::memory_order_acquire) == kIdle && est.valid &&
                   !tracker_.Finished() && tracker_.next_waypoint() < scenario_.waypoints.size();
  const bool startable =
      magnitude >= planning_.field.min_magnitude && magnitude <= planning_.field.max_magnitude;
  if (due && !startable) ++deferred_;
  if (due && startable) {
    next_request_ = m.time + options_.replan_period;
    request_.time = m.time;
    // With the phase known, the plan is made on the swaying model from the mean axis, its sway's
    // phase moved to the request's time (φ̄(t) = atan(−a sin(ν t + θ)), ν = ω / V_X̄).
    request_.swaying = sway_known;
    swaying_asked_ = sway_known;
    if (request_.swaying) {
      request_.sway = *sway_;
      request_.sway.phase =
          std::remainder(est.sway_phase + sway_->angular_velocity / sway_->amplitude_x * m.time,
                         2.0 * std::numbers::pi);
      request_.pose = {est.position.x(), est.position.y(), est.mean_axis};
    } else {
      request_.pose = {est.position.x(), est.position.y(), est.body_angle};
    }
    request_.field = start_field;
    request_.acting = tracker_.acting_field();
    // The cell as estimated now (its speed and torque scales), so the plan is the path this cell
    // swims, not the nominal one's.
    // A weaker cell than estimated while an obstacle stands in the way (torque margins).
    const bool obstacle_ahead = ObstacleInTheWay(
        planning_, est.position, planning_.waypoints[tracker_.next_waypoint()].position);
    const double margin = obstacle_ahead
                              ? std::max(options_.torque_margin, options_.obstacle_torque_margin)
                              : options_.torque_margin;
    request_.cell = options_.plan_with_estimated_cell ? ReplanningCell(planning_.cell, est, margin)
                                                      : planning_.cell;
    request_.next_waypoint = tracker_.next_waypoint();
    const std::size_t last =
        std::min(scenario_.waypoints.size(),
                 request_.next_waypoint + static_cast<std::size_t>(options_.horizon_waypoints)) -
        1;
    request_.window_last = last;
    // The followed plan is held against the offer only while it can still deliver: the cell
    // near it (within the last waypoint's radius) and short of its arrival there.
    const ReferencePath& followed = tracker_.reference();
    const double remaining =
        followed.arrival(last) -
        followed.samples()[std::min(tracker_.progress(), followed.samples().size() - 1)].time;
    const bool trusted = replanned_ && remaining > 0.0 &&
                         tracker_.tracking_error() <= scenario_.waypoints[last].radius;
    request_.followed_remaining = trusted ? remaining : std::numeric_limits<double>::quiet_NaN();
    ++requested_;
    state_.store(kRequested, std::memory_order_release);
  }
  return field;
}

}  // namespace galvaplan::control
