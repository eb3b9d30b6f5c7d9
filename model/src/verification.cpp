#include "galvaplan/model/verification.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <sstream>

#include "galvaplan/model/monte_carlo.hpp"
#include "galvaplan/model/units.hpp"

namespace galvaplan::model {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

std::string Fmt(double v, int precision = 4) {
  std::ostringstream os;
  os.precision(precision);
  os << v;
  return os.str();
}
std::string Um(double m) {
  return Fmt(units::ToMicrometres(m)) + " um";
}

std::string Vcm(double v_per_m) {
  return Fmt(units::ToVoltsPerCentimetre(v_per_m)) + " V/cm";
}

// Verification simulates long schedules in segments of this length [s] and keeps at most about
// this many samples of the path in the report (the judges see every sample).
constexpr double kSegment = 60.0;
constexpr double kKeptSamples = 2.0e5;

// The schedule from t0 on, with t0 as its time 0.
FieldSchedule ScheduleFrom(const FieldSchedule& schedule, double t0) {
  std::vector<FieldSchedule::Row> rows{{0.0, schedule.FieldAt(t0)}};
  for (const FieldSchedule::Row& r : schedule.rows())
    if (r.time > t0) rows.push_back({r.time - t0, r.field});
  return FieldSchedule(std::move(rows));
}

// The in-order waypoint rule over a sampled path.
std::vector<WaypointResult> CheckWaypoints(const Scenario& s, const std::vector<double>& times,
                                           const std::vector<Pose>& poses) {
  WaypointSequence sequence(s.waypoints);
  for (std::size_t i = 0; i < poses.size() && !sequence.Complete(); ++i)
    sequence.Add(times[i], poses[i]);
  return sequence.results();
}

std::vector<Pose> Poses(const SimulationResult<FullDynamics::State>& r) {
  std::vector<Pose> poses;
  poses.reserve(r.states.size());
  for (const auto& q : r.states)
    poses.push_back(PoseOf(q));
  return poses;
}

void CheckSchedule(const Scenario& s, const FieldSchedule& schedule, VerificationReport& rep) {
  const auto& rows = schedule.rows();
  const double e_max = s.field.max_magnitude, e_min = s.field.min_magnitude;
  bool above_reported = false, below_reported = false;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const double m = rows[i].field.norm();
    rep.max_field = std::max(rep.max_field, m);
    if (m > e_max * (1 + 1e-12) && !above_reported) {
      above_reported = true;
      rep.violations.push_back({Violation::Kind::kFieldAboveMax, rows[i].time, m, e_max,
                                "|E| = " + Vcm(m) + " at t = " + Fmt(rows[i].time) +
                                    " s is above field.max_V_per_cm = " + Vcm(e_max)});
    }
  }
  // E_min while the field is on: at every row and the minimum over each linear segment.
  for (std::size_t i = 0; i < rows.size() && !below_reported; ++i) {
    const FieldVector a = rows[i].field;
    double lowest = a.norm(), when = rows[i].time;
    bool on = lowest > 0.0;
    if (i + 1 < rows.size() && rows[i + 1].time > rows[i].time) {
      const FieldVector d = rows[i + 1].field - a;
      const double sd =
          d.squaredNorm() > 0.0 ? std::clamp(-a.dot(d) / d.squaredNorm(), 0.0, 1.0) : 0.0;
      const double m = (a + sd * d).norm();
      on = on || rows[i + 1].field.norm() > 0.0;
      if (m < lowest) {
        lowest = m;
        when = rows[i].time + sd * (rows[i + 1].time - rows[i].time);
      }
    }
    if (on && lowest < e_min * (1 - 1e-12)) {
      below_reported = true;
      rep.violations.push_back(
          {Violation::Kind::kFieldBelowMin, when, lowest, e_min,
           "|E| = " + Vcm(lowest) + " at t = " + Fmt(when) + " s is below field.min_V_per_cm = " +
               Vcm(e_min) + " while the field is on (only exactly 0, the field off, is allowed)"});
    }
  }
  RatePeak peak = PeakRate(schedule);
  // A schedule that continues another starts at the start field: anything else is a jump.
  const bool joins = !s.start_field || rows.empty() ||
                     (rows.front().field - *s.start_field).norm() <= 1e-9 * std::max(1.0, e_max);
  if (!joins) peak = {kInf, 0.0};
  rep.peak_rate = peak.rate;
  rep.peak_rate_time = peak.time;
  rep.max_rate = s.field.max_rate;
  if (s.field.max_rate && peak.rate > *s.field.max_rate * (1 + 1e-9)) {
    const std::string what =
        !joins ? "a jump at t = 0 from the start field (" +
                     Fmt(units::ToVoltsPerCentimetre(s.start_field->x())) + ", " +
                     Fmt(units::ToVoltsPerCentimetre(s.start_field->y())) + ") V/cm to (" +
                     Fmt(units::ToVoltsPerCentimetre(rows.front().field.x())) + ", " +
                     Fmt(units::ToVoltsPerCentimetre(rows.front().field.y())) + ") V/cm"
        : std::isinf(peak.rate) ? "a jump (two rows at t = " + Fmt(peak.time) + " s)"
                                : "|dE/dt| = " + Fmt(units::ToVoltsPerCentimetre(peak.rate)) +
                                      " V/cm/s after t = " + Fmt(peak.time) + " s";
    rep.violations.push_back(
        {Violation::Kind::kRate, peak.time, peak.rate, *s.field.max_rate,
         "field rate: " + what + " exceeds field.max_rate_V_per_cm_per_s = " +
             Fmt(units::ToVoltsPerCentimetre(*s.field.max_rate)) +
             " V/cm/s; set it to 'unlimited' (or higher) in the scenario to allow it"});
  }
  if (s.max_duration && schedule.Duration() > *s.max_duration * (1 + 1e-12)) {
    rep.violations.push_back({Violation::Kind::kDuration, *s.max_duration, schedule.Duration(),
                              *s.max_duration,
                              "the schedule lasts " + Fmt(schedule.Duration()) +
                                  " s, longer than max_duration_s = " + Fmt(*s.max_duration)});
  }
}

// The chamber and the obstacles over a sampled path; `constraints` is reset first.
void RunConstraints(PathConstraints& constraints, const std::vector<double>& times,
                    const std::vector<Pose>& poses) {
  constraints.Reset();
  for (std::size_t i = 0; i < poses.size(); ++i)
    constraints.Add(times[i], poses[i]);
}

// The judged chamber and obstacles as violations.
void ReportPath(const Scenario& s, const PathConstraints& constraints, VerificationReport& rep) {
  if (const auto& exit = constraints.chamber_exit()) {
    rep.violations.push_back({Violation::Kind::kChamber, exit->time, exit->distance, 0.0,
                              "the cell leaves the chamber at t = " + Fmt(exit->time) + " s (" +
                                  Um(exit->distance) + " outside, at (" + Um(exit->pose.x) + ", " +
                                  Um(exit->pose.y) + "))"});
  }
  for (std::size_t k = 0; k < s.obstacles.size(); ++k) {
    const PathConstraints::ObstacleContact& c = constraints.contacts()[k];
    if (!c.touched) continue;
    rep.violations.push_back(
        {Violation::Kind::kObstacle, c.first_time, c.deepest, s.obstacles[k].radius,
         "the cell enters obstacles[" + std::to_string(k) + "] at t = " + Fmt(c.first_time) +
             " s (up to " + Um(c.deepest) + " deep)"});
  }
}

}  // namespace

void VerificationOptions::Validate() const {
  if (!std::isfinite(sample_interval) || sample_interval <= 0.0 || sample_interval > 0.01) {
    throw std::invalid_argument("verification sample_interval must be in (0, 0.01] s");
  }
  if (monte_carlo_cells < 0 || monte_carlo_cells > 1'000'000) {
    throw std::invalid_argument("verification monte_carlo_cells must be in [0, 1e6]");
  }
  sway.Validate();
}

RatePeak PeakRate(const FieldSchedule& schedule) {
  RatePeak peak;
  const auto& rows = schedule.rows();
  for (std::size_t i = 1; i < rows.size(); ++i) {
    const double dt = rows[i].time - rows[i - 1].time;
    const double de = (rows[i].field - rows[i - 1].field).norm();
    const double rate = dt > 0.0 ? de / dt : (de > 0.0 ? kInf : 0.0);
    if (rate > peak.rate) peak = {rate, rows[i - 1].time};
  }
  return peak;
}

SwayPath PlannedSwayPath(const Scenario& scenario, double from, double duration) {
  if (!scenario.planned_sway) return SwayPath();
  SwayParameters p = *scenario.planned_sway;
  p.noise_magnitude = 0.0;
  p.phase += p.angular_velocity / p.amplitude_x * from;  // the spiral's phase at `from`
  return SwayPath(p, duration, 0);
}

FieldSchedule ActingFieldSchedule(const FieldSchedule& schedule, double tau,
                                  const FieldVector& start, double step, double until) {
  if (!(tau > 0.0) || !(step > 0.0) || schedule.empty() || !std::isfinite(until)) {
    throw std::invalid_argument("ActingFieldSchedule needs a lag > 0, a step > 0 and a schedule");
  }
  const std::vector<FieldSchedule::Row>& in = schedule.rows();
  std::vector<FieldSchedule::Row> out;
  out.reserve(static_cast<std::size_t>(std::max(until, 0.0) / step) + in.size() + 2);
  FieldVector y = start;
  out.push_back({0.0, y});
  // Over a span h with the applied field linear from u_a to u_b (s = h/τ, φ = e^(−s),
  // q = (1 − φ)/s): y_b = φ y_a + (q − φ) u_a + (1 − q) u_b.
  const auto advance = [&](double h, const FieldVector& ua, const FieldVector& ub) {
    const double x = h / tau, phi = std::exp(-x);
    const double q = x < 1e-8 ? 1.0 - 0.5 * x : -std::expm1(-x) / x;
    y = phi * y + (q - phi) * ua + (1.0 - q) * ub;
  };
  const auto span = [&](double t0, double t1, const FieldVector& u0, const FieldVector& u1) {
    const double h = t1 - t0;
    if (!(h > 0.0)) return;
    const int n = static_cast<int>(std::ceil(h / step - 1e-9));
    for (int k = 0; k < n; ++k) {
      const double a = static_cast<double>(k) / n, b = static_cast<double>(k + 1) / n;
      advance(h / n, u0 + (u1 - u0) * a, u0 + (u1 - u0) * b);
      out.push_back({k + 1 == n ? t1 : t0 + h * b, y});
    }
  };
  for (std::size_t i = 1; i < in.size() && in[i - 1].time < until; ++i) {
    const bool cut = in[i].time > until;  // the last span ends at `until`
    span(in[i - 1].time, cut ? until : in[i].time, in[i - 1].field,
         cut ? schedule.FieldAt(until) : in[i].field);
  }
  if (until > schedule.Duration())
    span(schedule.Duration(), until, in.back().field, in.back().field);
  return FieldSchedule(std::move(out));
}

FullDynamics::State InitialFullState(const Scenario& scenario) {
  FullDynamics::State q =
      FullDynamics::AtRest(scenario.start.x, scenario.start.y, scenario.start.heading);
  if (scenario.start_field) {
    // A swaying cell's cilia act at the swayed axis (Sec. 3.5; sway.hpp, noise-free at t = 0).
    const double axis =
        scenario.planned_sway
            ? scenario.start.heading + PlannedSwayPath(scenario, 0.0, 0.0).SpiralAngle(0.0)
            : scenario.start.heading;
    const FieldVector acting = scenario.planned_response_lag > 0.0
                                   ? FieldVector(scenario.StartActingField())
                                   : FieldVector(*scenario.start_field);
    const OverdampedDynamics::State rates = OverdampedDynamics(scenario.cell).Rates(axis, acting);
    q[FullDynamics::kVelocityX] = rates[0];
    q[FullDynamics::kVelocityY] = rates[1];
    q[FullDynamics::kAngularVelocity] = rates[2];
  }
  return q;
}

VerificationReport VerifySchedule(const Scenario& scenario, const FieldSchedule& schedule,
                                  const VerificationOptions& options) {
  scenario.Validate();
  options.Validate();
  VerificationReport rep;
  rep.duration =
      schedule.Duration() > 0.0 ? schedule.Duration() : scenario.max_duration.value_or(0.0);
  if (!(rep.duration > 0.0)) {
    throw std::invalid_argument(
        "the schedule has a single row and the scenario no max_duration_s: nothing to simulate");
  }
  CheckSchedule(scenario, schedule, rep);
  // The cell acts on the field through the planned lag: the path is simulated under that, the
  // acting field built segment by segment below (its rows every sample would otherwise grow
  // with the schedule).
  const double lag = scenario.planned_response_lag;
  FieldVector acting_start = scenario.StartActingField();

  const ExponentialIntegrator sim(FullDynamics(scenario.cell), {options.sample_interval});
  SimulationOptions so;
  so.duration = rep.duration;
  so.output_interval = options.sample_interval;
  const FullDynamics::State start = InitialFullState(scenario);
  // The path is judged as it is simulated, in segments of kSegment seconds (each from the state
  // the last one ended in, under the schedule from its start on), so memory does not grow with
  // the schedule: only every stride-th sample is kept in the report's trajectory.
  {
    const double dt = options.sample_interval;
    const double samples = std::floor(rep.duration / dt) + 2.0;
    if (samples > 1e11) {
      throw std::invalid_argument("the schedule is too long to verify at " + Fmt(dt * 1e3) +
                                  " ms samples");
    }
    const auto stride = static_cast<long>(std::max(1.0, std::ceil(samples / kKeptSamples)));
    WaypointSequence sequence(scenario.waypoints);
    PathConstraints constraints(scenario.chamber, scenario.obstacles);
    rep.trajectory.times.reserve(static_cast<std::size_t>(samples / static_cast<double>(stride)) +
                                 2);
    rep.trajectory.states.reserve(rep.trajectory.times.capacity());
    FullDynamics::State q = start;
    long k = 0;
    for (double t0 = 0.0; t0 < rep.duration;) {
      const double t1 =
          rep.duration - t0 <= kSegment * (1.0 + 1e-12) ? rep.duration : t0 + kSegment;
      SimulationOptions seg_options = so;
      seg_options.duration = t1 - t0;
      const std::optional<SwayPath> sway =
          scenario.planned_sway
              ? std::optional<SwayPath>(PlannedSwayPath(scenario, t0, seg_options.duration))
              : std::nullopt;
      const std::optional<FieldSchedule> shifted =
          t0 > 0.0 ? std::optional<FieldSchedule>(ScheduleFrom(schedule, t0)) : std::nullopt;
      const FieldSchedule& applied = shifted ? *shifted : schedule;
      const std::optional<FieldSchedule> acting =
          lag > 0.0 ? std::optional<FieldSchedule>(ActingFieldSchedule(
                          applied, lag, acting_start, options.sample_interval, t1 - t0))
                    : std::nullopt;
      if (acting) acting_start = acting->rows().back().field;
      const auto seg =
          sim.Simulate(q, acting ? *acting : applied, seg_options, sway ? &*sway : nullptr);
      for (std::size_t i = t0 > 0.0 ? 1 : 0; i < seg.times.size(); ++i, ++k) {
        const double t = t0 + seg.times[i];
        const Pose pose = PoseOf(seg.states[i]);
        if (!sequence.Complete()) sequence.Add(t, pose);
        constraints.Add(t, pose);
        const bool last = t1 >= rep.duration && i + 1 == seg.times.size();
        if (k % stride == 0 || last) {
          rep.trajectory.times.push_back(t);
          rep.trajectory.states.push_back(seg.states[i]);
        }
      }
      rep.trajectory.steps += seg.steps;
      q = seg.final_state;
      t0 = t1;
    }
    rep.trajectory.final_state = q;
    rep.trajectory.final_time = rep.duration;
    rep.waypoints = sequence.results();
    ReportPath(scenario, constraints, rep);
  }
  for (const WaypointResult& w : rep.waypoints)
    rep.max_miss = std::max(rep.max_miss, w.miss);

  if (options.monte_carlo_cells > 0) {
    MonteCarloOptions mc;
    mc.cells = options.monte_carlo_cells;
    mc.seed = options.seed;
    mc.threads = options.threads;
    mc.sway_parameters = options.sway;
    // A cell succeeds when it reaches every waypoint in order and never touches an obstacle nor
    // leaves the chamber. Each cell is judged in its worker; its path is not kept.
    std::vector<char> succeeded(static_cast<std::size_t>(mc.cells), 0);
    // Each cell runs the whole schedule: through a lag, under the whole acting field.
    const std::optional<FieldSchedule> acting =
        lag > 0.0 ? std::optional<FieldSchedule>(
                        ActingFieldSchedule(schedule, lag, scenario.StartActingField(),
                                            options.sample_interval, rep.duration))
                  : std::nullopt;
    RunMonteCarlo(scenario.cell, start, acting ? *acting : schedule, so, mc,
                  [&](int index, const CellOutcome& c) {
                    const std::vector<Pose> cell_poses = Poses(c.result);
                    const auto w = CheckWaypoints(scenario, c.result.times, cell_poses);
                    PathConstraints constraints(scenario.chamber, scenario.obstacles);
                    RunConstraints(constraints, c.result.times, cell_poses);
                    succeeded[static_cast<std::size_t>(index)] =
                        !constraints.Violated() &&
                        std::all_of(w.begin(), w.end(),
                                    [](const WaypointResult& x) { return x.reached; });
                  },
                  {options.sample_interval});
    const auto success = std::count(succeeded.begin(), succeeded.end(), 1);
    rep.monte_carlo_cells = mc.cells;
    rep.monte_carlo_success = static_cast<double>(success) / mc.cells;
  }
  const bool all_reached = std::all_of(rep.waypoints.begin(), rep.waypoints.end(),
                                       [](const WaypointResult& w) { return w.reached; });
  rep.passed = all_reached && rep.violations.empty();
  return rep;
}

std::string VerificationReport::BriefReport() const {
  const auto reached = std::count_if(waypoints.begin(), waypoints.end(),
                                     [](const WaypointResult& w) { return w.reached; });
  std::string s =
      std::string("verification ") + (passed ? "passed" : "FAILED") + ": " +
      std::to_string(reached) + "/" + std::to_string(waypoints.size()) +
      " waypoints reached in order, " +
      (violations.empty() ? "no violations" : std::to_string(violations.size()) + " violation(s)") +
      " (full model, " + Fmt(duration) + " s)";
  if (monte_carlo_success) {
    s += "; Monte Carlo: " + Fmt(100.0 * *monte_carlo_success) + " % of " +
         std::to_string(monte_carlo_cells) +
         " noisy cells reach every waypoint without touching an obstacle or the chamber's wall";
  }
  return s;
}

std::string VerificationReport::FullReport() const {
  std::ostringstream os;
  os << BriefReport() << "\n";
  for (const WaypointResult& w : waypoints) {
    os << "  waypoint " << w.index << ": ";
    if (w.reached) {
      os << "reached at t = " << Fmt(w.time, 6) << " s, heading "
         << Fmt(units::ToDegrees(std::remainder(w.heading, 2.0 * std::numbers::pi))) << " deg\n";
    } else {
      if (w.attempted) {
        os << "NOT reached; closest approach " << Um(w.closest) << " (missed by " << Um(w.miss)
           << ")\n";
      } else {
        os << "not attempted (an earlier waypoint was missed)\n";
      }
    }
  }
  os << "  largest |E| " << Vcm(max_field) << "; peak rate "
     << (std::isinf(peak_rate) ? std::string("a jump")
                               : Fmt(units::ToVoltsPerCentimetre(peak_rate)) + " V/cm/s")
     << " at t = " << Fmt(peak_rate_time) << " s (limit "
     << (max_rate ? Fmt(units::ToVoltsPerCentimetre(*max_rate)) + " V/cm/s"
                  : std::string("unlimited"))
     << ")\n";
  for (const Violation& v : violations)
    os << "  violation: " << v.message << "\n";
  return os.str();
}

}  // namespace galvaplan::model
