#include "galvaplan/control/closed_loop.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace galvaplan::control {
namespace {

// Counts and histograms of a set of cells; merged by adding, so the order does not matter.
struct Statistics {
  long cells = 0, succeeded = 0, missed = 0, collision = 0, chamber = 0, timeout = 0;
  long clipped = 0, ticks = 0;
  double completion_max = 0.0;
  std::vector<long> completion;  // successes per completion-time bin
  std::vector<long> update;      // Update calls per 2 % bin of nanoseconds
  ControllerTally tally;         // what the controllers counted of their own work

  // Update times in bins of 1/64 of an octave (1.1 % wide) from 1 ns: the bin of v ns is
  // 64·e + the top 6 bits of the mantissa, v = m·2^e (no logarithm on the hot path).
  static constexpr int kUpdateBinsPerOctave = 64;
  static constexpr int kUpdateBins = 40 * kUpdateBinsPerOctave;  // up to 2^40 ns

  Statistics(std::size_t completion_bins)
      : completion(completion_bins, 0), update(kUpdateBins, 0) {}

  void AddUpdate(long nanoseconds) {
    int exponent = 0;
    const double mantissa = std::frexp(std::max(1.0, static_cast<double>(nanoseconds)), &exponent);
    const long bin = kUpdateBinsPerOctave * (exponent - 1) +
                     static_cast<long>((2.0 * mantissa - 1.0) * kUpdateBinsPerOctave);
    ++update[static_cast<std::size_t>(std::clamp(bin, 0L, static_cast<long>(kUpdateBins) - 1))];
  }
  // The value at the middle of bin b [ns].
  static double UpdateBinValue(long b) {
    const long octave = b / kUpdateBinsPerOctave, step = b % kUpdateBinsPerOctave;
    return std::ldexp(1.0 + (static_cast<double>(step) + 0.5) / kUpdateBinsPerOctave,
                      static_cast<int>(octave));
  }
  void Merge(const Statistics& o) {
    cells += o.cells;
    succeeded += o.succeeded;
    missed += o.missed;
    collision += o.collision;
    chamber += o.chamber;
    timeout += o.timeout;
    clipped += o.clipped;
    ticks += o.ticks;
    completion_max = std::max(completion_max, o.completion_max);
    for (std::size_t i = 0; i < completion.size(); ++i)
      completion[i] += o.completion[i];
    for (std::size_t i = 0; i < update.size(); ++i)
      update[i] += o.update[i];
    tally.Merge(o.tally);
  }
};

// The smallest bin index whose cumulative count reaches q of the total, or -1 when empty.
long QuantileBin(const std::vector<long>& histogram, double q) {
  long total = 0;
  for (long c : histogram)
    total += c;
  if (total == 0) return -1;
  const auto rank = static_cast<long>(std::ceil(q * static_cast<double>(total)));
  long seen = 0;
  for (std::size_t i = 0; i < histogram.size(); ++i) {
    seen += histogram[i];
    if (seen >= std::max(1L, rank)) return static_cast<long>(i);
  }
  return static_cast<long>(histogram.size()) - 1;
}

struct RunContext {
  const model::Scenario& scenario;
  const ClosedLoopOptions& options;
  double deadline;
  double completion_bin;
};

void RunCell(const RunContext& rc, int index, model::Plant& plant, Controller& controller,
             CellRecord& record, Statistics& stats) {
  const model::Scenario& scenario = rc.scenario;
  const ClosedLoopOptions& options = rc.options;
  record.index = options.first_cell + index;
  record.cell =
      model::DrawPlantCell(scenario, options.seed, static_cast<std::uint64_t>(record.index));
  record.trajectory.clear();
  const std::optional<FieldVector> initial =
      options.initial_field ? options.initial_field : scenario.start_field;
  plant.Reset(record.cell, initial);
  ControlContext context = PlantContext(scenario);
  context.initial_field = initial;
  controller.Reset(context);

  const int stride = options.trajectory_stride;
  double finished_at = -1.0;
  Outcome outcome = Outcome::kTimeout;
  double time = 0.0;
  for (;;) {
    const Measurement m = PlantMeasurement(plant);
    const auto t0 = std::chrono::steady_clock::now();
    const FieldVector command = controller.Update(m);
    const auto t1 = std::chrono::steady_clock::now();
    stats.AddUpdate(std::chrono::duration_cast<std::chrono::nanoseconds>(t1 - t0).count());
    controller.BackgroundWork();

    const double t = plant.time();
    const double x = plant.state()[model::FullDynamics::kX];
    const double y = plant.state()[model::FullDynamics::kY];
    const double b = plant.body_angle();
    const long tick = plant.ticks();
    plant.Step(command);
    if (stride > 0 && tick % stride == 0) {
      record.trajectory.push_back(
          {t, x, y, b, plant.applied_field().x(), plant.applied_field().y()});
    }

    const model::Plant::Status status = plant.status();
    if (status != model::Plant::Status::kRunning) {
      time = plant.decided_time();
      switch (status) {
        case model::Plant::Status::kSucceeded:
          outcome = time <= rc.deadline ? Outcome::kSucceeded : Outcome::kTimeout;
          break;
        case model::Plant::Status::kCollision:
          outcome = Outcome::kCollision;
          break;
        default:
          outcome = Outcome::kChamber;
          break;
      }
      break;
    }
    if (plant.time() >= rc.deadline + plant.judge_delay()) {
      outcome = finished_at >= 0.0 ? Outcome::kMissedWaypoint : Outcome::kTimeout;
      time = plant.time();
      break;
    }
    if (controller.Finished()) {
      if (finished_at < 0.0) finished_at = plant.time();
      if (plant.time() >= finished_at + kFinishGrace + plant.judge_delay()) {
        outcome = Outcome::kMissedWaypoint;
        time = plant.time();
        break;
      }
    }
  }
  record.outcome = outcome;
  record.time = time;
  record.waypoints_reached = plant.waypoints().next();
  record.clipped_ticks = plant.clipped_ticks();
  record.ticks = plant.ticks();

  controller.Tally(stats.tally);
  ++stats.cells;
  stats.clipped += record.clipped_ticks;
  stats.ticks += record.ticks;
  switch (outcome) {
    case Outcome::kSucceeded: {
      ++stats.succeeded;
      stats.completion_max = std::max(stats.completion_max, time);
      const auto bin = static_cast<std::size_t>(std::max(0.0, time / rc.completion_bin));
      ++stats.completion[std::min(bin, stats.completion.size() - 1)];
      break;
    }
    case Outcome::kMissedWaypoint:
      ++stats.missed;
      break;
    case Outcome::kCollision:
      ++stats.collision;
      break;
    case Outcome::kChamber:
      ++stats.chamber;
      break;
    case Outcome::kTimeout:
      ++stats.timeout;
      break;
  }
}

std::string Percent(double fraction) {
  std::ostringstream os;
  os.setf(std::ios::fixed);
  os.precision(1);
  os << 100.0 * fraction << " %";
  return os.str();
}

std::string Seconds(double s) {
  std::ostringstream os;
  os.precision(4);
  os << s << " s";
  return os.str();
}

}  // namespace

Measurement PlantMeasurement(const model::Plant& plant) {
  Measurement m;
  m.time = plant.time();
  if (const model::CameraFrame* frame = plant.latest_frame()) {
    m.valid = true;
    m.frame_time = frame->time;
    m.position = frame->position;
    m.body_angle = frame->body_angle;
  }
  return m;
}

ControlContext PlantContext(const model::Scenario& scenario) {
  ControlContext context;
  context.scenario = &scenario;
  context.tick_period = 1.0 / scenario.plant.actuator_rate;
  context.initial_field = scenario.start_field;
  context.camera_period = 1.0 / scenario.plant.camera_rate;
  context.camera_latency = scenario.plant.camera_latency;
  context.position_noise = scenario.plant.position_noise;
  context.angle_noise = scenario.plant.angle_noise;
  context.response_lag = scenario.plant.response_lag;
  if (scenario.plant.sway) {
    model::SwayParameters sway;  // the nominal sway; each cell's phase is its own
    sway.angular_velocity = scenario.plant.sway_angular_velocity;
    sway.amplitude_y = scenario.plant.sway_amplitude;
    sway.noise_magnitude = scenario.plant.noise_magnitude;
    context.sway = sway;
  }
  return context;
}

double DefaultTimeout(const model::Scenario& scenario) {
  double length = 0.0;
  Eigen::Vector2d from(scenario.start.x, scenario.start.y);
  for (const model::Waypoint& w : scenario.waypoints) {
    length += (w.position - from).norm();
    from = w.position;
  }
  return 10.0 + 4.0 * length / scenario.cell.RegularSpeed();
}

std::array<double, 2> WilsonInterval(long successes, long trials) {
  if (trials <= 0) return {0.0, 1.0};
  constexpr double z = 1.96;
  const double n = static_cast<double>(trials);
  const double p = static_cast<double>(successes) / n;
  const double denominator = 1.0 + z * z / n;
  const double centre = (p + z * z / (2.0 * n)) / denominator;
  const double half = z * std::sqrt(p * (1.0 - p) / n + z * z / (4.0 * n * n)) / denominator;
  return {std::max(0.0, centre - half), std::min(1.0, centre + half)};
}

const char* OutcomeName(Outcome outcome) {
  switch (outcome) {
    case Outcome::kSucceeded:
      return "succeeded";
    case Outcome::kMissedWaypoint:
      return "missed_waypoint";
    case Outcome::kCollision:
      return "collision";
    case Outcome::kChamber:
      return "chamber";
    case Outcome::kTimeout:
      return "timeout";
  }
  return "unknown";
}

void ClosedLoopOptions::Validate() const {
  if (cells < 1 || cells > 10'000'000) {
    throw std::invalid_argument("closed loop: cells must be in [1, 1e7], got " +
                                std::to_string(cells));
  }
  if (first_cell < 0 || first_cell > 1'000'000'000) {
    throw std::invalid_argument("closed loop: first_cell must be in [0, 1e9], got " +
                                std::to_string(first_cell));
  }
  if (threads < 0 || threads > 1024) {
    throw std::invalid_argument("closed loop: threads must be in [0, 1024], got " +
                                std::to_string(threads));
  }
  if (timeout && !(std::isfinite(*timeout) && *timeout > 0.0 && *timeout <= 1e5)) {
    throw std::invalid_argument("closed loop: timeout must be in (0, 1e5] s");
  }
  if (trajectory_stride < 0) {
    throw std::invalid_argument("closed loop: trajectory_stride must be >= 0");
  }
  if (initial_field && !initial_field->allFinite()) {
    throw std::invalid_argument("closed loop: initial_field must be finite");
  }
}

ClosedLoopSummary RunClosedLoop(const model::Scenario& scenario, const ControllerFactory& factory,
                                const ClosedLoopOptions& options) {
  scenario.Validate();
  options.Validate();
  if (!factory) throw std::invalid_argument("closed loop: no controller factory");
  const auto wall0 = std::chrono::steady_clock::now();
  const double deadline =
      options.timeout.value_or(scenario.max_duration.value_or(DefaultTimeout(scenario)));
  // Completion times to 0.1 ms, in at most 1e6 bins.
  const double completion_bin = std::max(ClosedLoopSummary::kCompletionBin, deadline / 1e6);
  const RunContext rc{scenario, options, deadline, completion_bin};
  const auto completion_bins = static_cast<std::size_t>(std::ceil(deadline / completion_bin)) + 1;
  const model::PlantOptions& po = scenario.plant;
  const double longest_sway =
      po.sway ? 2.0 * std::numbers::pi /
                    (po.sway_angular_velocity * (1.0 - po.sway_angular_velocity_spread))
              : 0.0;
  const double max_time = deadline + longest_sway + 1.0;

  const int n = options.cells;
  const unsigned hw = std::max(1u, std::thread::hardware_concurrency());
  const int threads = std::min(n, options.threads > 0 ? options.threads : static_cast<int>(hw));
  const int window = std::min(n, std::max(2, 4 * threads));

  struct Slot {
    CellRecord record;
    bool ready = false;
  };
  std::vector<Slot> slots(static_cast<std::size_t>(window));
  std::mutex mutex;
  std::condition_variable changed;
  int next = 0, emitted = 0;
  bool stop = false;
  std::exception_ptr failure;
  Statistics total(completion_bins);
  std::string name;

  auto fail = [&](std::exception_ptr e) {
    std::lock_guard lock(mutex);
    if (!failure) failure = e;
    stop = true;
    changed.notify_all();
  };

  auto work = [&] {
    try {
      std::unique_ptr<Controller> controller = factory();
      if (!controller) throw std::invalid_argument("closed loop: the factory made no controller");
      model::Plant plant(scenario, max_time);
      Statistics local(completion_bins);
      {
        std::lock_guard lock(mutex);
        if (name.empty()) name = controller->name();
      }
      for (;;) {
        int i = 0;
        {
          std::unique_lock lock(mutex);
          changed.wait(lock, [&] { return stop || next >= n || next < emitted + window; });
          if (stop || next >= n) break;
          i = next++;
        }
        Slot& slot = slots[static_cast<std::size_t>(i % window)];
        RunCell(rc, i, plant, *controller, slot.record, local);
        {
          std::lock_guard lock(mutex);
          slot.ready = true;
        }
        changed.notify_all();
      }
      std::lock_guard lock(mutex);
      total.Merge(local);
    } catch (...) {
      fail(std::current_exception());
    }
  };

  std::vector<std::thread> pool;
  pool.reserve(static_cast<std::size_t>(threads));
  for (int k = 0; k < threads; ++k)
    pool.emplace_back(work);
  try {
    for (int e = 0; e < n; ++e) {
      Slot& slot = slots[static_cast<std::size_t>(e % window)];
      {
        std::unique_lock lock(mutex);
        changed.wait(lock, [&] { return stop || slot.ready; });
        if (stop) break;
      }
      if (options.on_cell) options.on_cell(slot.record);
      {
        std::lock_guard lock(mutex);
        slot.ready = false;
        ++emitted;
      }
      changed.notify_all();
      if (options.progress) options.progress(e + 1, n);
    }
  } catch (...) {
    fail(std::current_exception());
  }
  for (std::thread& t : pool)
    t.join();
  if (failure) std::rethrow_exception(failure);

  ClosedLoopSummary s;
  s.controller = name;
  s.cells = static_cast<int>(total.cells);
  s.succeeded = static_cast<int>(total.succeeded);
  s.success_fraction = s.cells > 0 ? static_cast<double>(s.succeeded) / s.cells : 0.0;
  s.success_ci95 = WilsonInterval(total.succeeded, total.cells);
  s.missed_waypoint = static_cast<int>(total.missed);
  s.collision = static_cast<int>(total.collision);
  s.chamber = static_cast<int>(total.chamber);
  s.timeout = static_cast<int>(total.timeout);
  auto completion_at = [&](double q) {
    const long bin = QuantileBin(total.completion, q);
    return bin < 0
               ? 0.0
               : std::min((static_cast<double>(bin) + 0.5) * completion_bin, total.completion_max);
  };
  s.completion_median = completion_at(0.5);
  s.completion_p90 = completion_at(0.9);
  s.completion_max = total.completion_max;
  s.deadline = deadline;
  s.clipped_ticks = total.clipped;
  s.ticks = total.ticks;
  auto update_at = [&](double q) {
    const long bin = QuantileBin(total.update, q);
    return bin < 0 ? 0.0 : 1e-3 * Statistics::UpdateBinValue(bin);
  };
  s.update_p50_us = update_at(0.5);
  s.update_p99_us = update_at(0.99);
  s.tally = std::move(total.tally);
  s.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return s;
}

std::string ClosedLoopSummary::BriefReport() const {
  std::ostringstream os;
  os << controller << ": " << succeeded << "/" << cells << " cells reached every waypoint ("
     << Percent(success_fraction) << ", 95 % CI " << Percent(success_ci95[0]) << " - "
     << Percent(success_ci95[1]) << ")";
  if (succeeded > 0) os << ", median completion " << Seconds(completion_median);
  return os.str();
}

std::string ClosedLoopSummary::FullReport() const {
  std::ostringstream os;
  os << BriefReport() << "\n";
  os << "  failures: missed_waypoint " << missed_waypoint << ", collision " << collision
     << ", chamber " << chamber << ", timeout " << timeout << " (deadline " << Seconds(deadline)
     << ")\n";
  if (succeeded > 0) {
    os << "  completion: median " << Seconds(completion_median) << ", p90 "
       << Seconds(completion_p90) << ", max " << Seconds(completion_max) << "\n";
  }
  os << "  electrodes clipped " << clipped_ticks << " of " << ticks << " ticks; Update p50 "
     << update_p50_us << " us, p99 " << update_p99_us << " us; wall " << Seconds(wall_time) << "\n";
  if (!tally.counts.empty()) {
    os << "  " << controller << ":";
    const char* separator = " ";
    for (const auto& [name, n] : tally.counts) {
      os << separator << name << " " << n;
      separator = ", ";
    }
    os << "\n";
  }
  if (tally.Solves() > 0) {
    os << "  background solves: " << tally.Solves() << ", wall time p50 "
       << 1e3 * tally.SolveTimeQuantile(0.5) << " ms, p99 " << 1e3 * tally.SolveTimeQuantile(0.99)
       << " ms\n";
  }
  return os.str();
}

}  // namespace galvaplan::control
