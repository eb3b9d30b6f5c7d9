#include "galvaplan/control/receding_horizon.hpp"

#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>

namespace galvaplan::control {
namespace {
bool PositiveFinite(double v) {
  return std::isfinite(v) && v > 0.0;
}
TrackingController::Options WithPlanCell(TrackingController::Options o,
                                         const model::CellParameters& cell) {
  o.plan_cell = cell;
  return o;
}
}  // namespace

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
  if (!PositiveFinite(deadline)) fail("deadline must be > 0 s");
  tracking.Validate();
  reserve.Validate();
  if (const std::string e = replanning.ValidationError(); !e.empty()) fail(e);
}

RecedingHorizonController::RecedingHorizonController(const model::Scenario& scenario,
                                                     model::FieldSchedule plan,
                                                     const Options& options)
    : scenario_(scenario),
      planning_(TrackingScenario(scenario, options.reserve)),
      plan_(std::move(plan)),
      options_(options),
      tracker_(plan_, WithPlanCell(options.tracking, planning_.cell)),
      spare_(std::make_unique<ReferencePath>()) {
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
  // A spare reference with the first plan's capacity, so the first swap does not shrink it.
  spare_->Build(planning_.cell, scenario_.start, plan_, options_.tracking.reference_step,
                options_.tracking.extension, options_.tracking.weights);
  state_.store(kIdle);
  next_request_ = options_.replan_period;
  requested_ = installed_ = failed_ = stale_ = 0;
  if (options_.threaded) {
    worker_ = std::thread([this] {
      while (!stop_.load()) {
        {
          std::unique_lock lock(mutex_);
          // Bounded wait: Update signals without the mutex, so a wake-up may be missed.
          wake_.wait_for(lock, std::chrono::milliseconds(5),
                         [this] { return stop_.load() || state_.load() == kRequested; });
        }
        if (stop_.load()) break;
        if (state_.load(std::memory_order_acquire) == kRequested) Solve(true);
      }
    });
  }
}

RecedingHorizonController::Counters RecedingHorizonController::counters() const {
  return {requested_.load(), installed_.load(), failed_.load(), stale_.load()};
}

void RecedingHorizonController::Solve(bool threaded) noexcept {
  try {
    const auto t0 = std::chrono::steady_clock::now();
    const auto& all = planning_.waypoints;
    ahead_.clear();
    for (std::size_t k = request_.next_waypoint;
         k < all.size() && ahead_.size() < static_cast<std::size_t>(options_.horizon_waypoints);
         ++k) {
      ahead_.push_back(all[k]);
    }
    if (ahead_.empty()) {
      ++failed_;
      state_.store(kIdle, std::memory_order_release);
      return;
    }
    optimal_control::StartState start;
    start.pose = request_.pose;
    start.field = request_.field;
    start.time = request_.time;
    optimal_control::ReplanningProblem::Budget budget;
    budget.max_iterations = options_.max_iterations;
    if (threaded) {
      budget.wall_time = options_.deadline;
      budget.cancel = &stop_;
    }
    const auto result = problem_->Solve(start, ahead_, budget);
    if (!result.summary.IsSuccess()) {
      ++failed_;
      state_.store(kIdle, std::memory_order_release);
      return;
    }
    spare_->Build(planning_.cell, request_.pose, result.schedule, options_.tracking.reference_step,
                  options_.tracking.extension, options_.tracking.weights);
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ready_at_ = request_.time + (threaded ? elapsed : options_.latency);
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
    if (late || passed) {
      ++stale_;
    } else {
      tracker_.SwapReference(spare_);
      ++installed_;
    }
    state_.store(kIdle, std::memory_order_release);
  }
  const FieldVector field = tracker_.Update(m);
  const StateEstimate& est = tracker_.estimator().estimate();
  if (m.time >= next_request_ - 1e-12) {
    next_request_ += options_.replan_period;
    if (next_request_ <= m.time) next_request_ = m.time + options_.replan_period;
    if (state_.load(std::memory_order_acquire) == kIdle && est.valid && !tracker_.Finished() &&
        tracker_.next_waypoint() < scenario_.waypoints.size()) {
      request_.time = m.time;
      request_.pose = {est.position.x(), est.position.y(), est.body_angle};
      request_.field = field;
      request_.next_waypoint = tracker_.next_waypoint();
      ++requested_;
      state_.store(kRequested, std::memory_order_release);
      if (options_.threaded) wake_.notify_one();
    }
  }
  return field;
}

}  // namespace galvaplan::control
