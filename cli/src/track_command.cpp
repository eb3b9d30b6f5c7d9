// galvaplan track SCENARIO --controller NAME --cells N --seed S --out DIR: closed-loop Monte
// Carlo in the scenario's `plant:` world (control/closed_loop.hpp). Writes DIR/summary.json,
// DIR/cells.csv, DIR/trajectories.csv and DIR/plot.png, all or none. Exit 0 when it ran (whatever
// the success fraction), 1 when the plan it needed could not be made, 2 for bad input.
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include "cli_common.hpp"
#include "commands.hpp"
#include "galvaplan/calibration/track.hpp"
#include "galvaplan/control/baselines.hpp"
#include "galvaplan/control/closed_loop.hpp"
#include "galvaplan/control/controllers.hpp"
#include "galvaplan/control/receding_horizon.hpp"
#include "galvaplan/control/tracking.hpp"
#include "galvaplan/model/units.hpp"
#include "galvaplan/planners/pipeline.hpp"
#include "inputs.hpp"
#include "outputs.hpp"
#include "plotting.hpp"
#include "progress_bar.hpp"
#include "staged_directory.hpp"
#include "validators.hpp"

namespace galvaplan::cli {
namespace {

using namespace galvaplan::model;
using nlohmann::json;

struct TrackFlags {
  std::string scenario;
  std::string controller = "point";
  std::string schedule;
  std::string out;
  int cells = 200;
  int first_cell = 0;
  std::uint64_t seed = 1;
  int threads = 0;
  int trajectory_every = 1;
  double replan_period_ms = 100.0;
  std::optional<double> judge_margin_sigmas;                // empty: the controller's default
  std::optional<double> torque_margin, torque_prior_sigma;  // empty: the controllers' defaults
  std::optional<double> obstacle_torque_margin;
  std::optional<double> lag_settling_ms;  // empty: the tracker's default
  double warm_start_capture_um = 0.0;
  bool no_return_to_missed = false;
  bool plan_with_lag = false;
  bool no_lag_aware_feedback = false;
  bool field_ahead_only = false;
  std::string field_side;   // empty: the controller's default
  std::string blind_field;  // empty: the controller's default
  bool replan_from_commanded_field = false;
  bool no_estimated_cell = false;
  bool no_other_side = false;
  bool no_sway_planning = false;
  bool track_files = false;
  // Empty: the controller's default reserve (DefaultReserve).
  std::optional<double> reserve_clearance_um, reserve_turn, reserve_waypoint, reserve_rate,
      reserve_min_field, reserve_turn_rate;
  bool no_plot = false;
  // Plant overrides (file units).
  std::optional<std::string> sway;
  std::optional<double> noise_magnitude, mismatch_fraction, start_error_um, start_error_deg,
      response_lag_ms, camera_hz, camera_latency_ms, position_noise_um, angle_noise_deg,
      actuator_hz, sway_amplitude, sway_omega;
};

// Flags of the same names as the plant: keys override the scenario's block.
void ApplyPlantFlags(const TrackFlags& o, Scenario& s) {
  constexpr double um = units::kMetresPerMicrometre, deg = units::kRadiansPerDegree, ms = 1e-3;
  PlantOptions& p = s.plant;
  if (o.sway) {
    if (*o.sway != "paper" && *o.sway != "none") {
      throw UsageError("--sway must be paper or none, got '" + *o.sway + "'");
    }
    p.sway = *o.sway == "paper";
  }
  if (o.sway_omega) p.sway_angular_velocity = *o.sway_omega;
  if (o.sway_amplitude) p.sway_amplitude = *o.sway_amplitude;
  if (o.noise_magnitude) p.noise_magnitude = *o.noise_magnitude;
  if (o.mismatch_fraction) p.mismatch_fraction = *o.mismatch_fraction;
  if (o.start_error_um) p.start_error = um * *o.start_error_um;
  if (o.start_error_deg) p.start_heading_error = deg * *o.start_error_deg;
  if (o.response_lag_ms) p.response_lag = ms * *o.response_lag_ms;
  if (o.camera_hz) p.camera_rate = *o.camera_hz;
  if (o.camera_latency_ms) p.camera_latency = ms * *o.camera_latency_ms;
  if (o.position_noise_um) p.position_noise = um * *o.position_noise_um;
  if (o.angle_noise_deg) p.angle_noise = deg * *o.angle_noise_deg;
  if (o.actuator_hz) p.actuator_rate = *o.actuator_hz;
  const auto problems = p.Problems();
  if (!problems.empty()) {
    // "plant.camera_hz: ..." names the flag too: --camera-hz.
    std::string flag = problems.front().key.substr(problems.front().key.find('.') + 1);
    for (char& c : flag)
      if (c == '_') c = '-';
    throw UsageError(problems.front().key + " (--" + flag + "): " + problems.front().message);
  }
}

json PlantJson(const PlantOptions& p) {
  using units::ToDegrees;
  using units::ToMicrometres;
  return {{"sway", p.sway ? "paper" : "none"},
          {"sway_omega_rad_per_s", p.sway_angular_velocity},
          {"sway_amplitude", p.sway_amplitude},
          {"sway_omega_spread", p.sway_angular_velocity_spread},
          {"sway_amplitude_spread", p.sway_amplitude_spread},
          {"noise_magnitude", p.noise_magnitude},
          {"mismatch_fraction", p.mismatch_fraction},
          {"start_error_um", ToMicrometres(p.start_error)},
          {"start_error_deg", ToDegrees(p.start_heading_error)},
          {"response_lag_ms", 1e3 * p.response_lag},
          {"camera_hz", p.camera_rate},
          {"camera_latency_ms", 1e3 * p.camera_latency},
          {"position_noise_um", ToMicrometres(p.position_noise)},
          {"angle_noise_deg", ToDegrees(p.angle_noise)},
          {"actuator_hz", p.actuator_rate}};
}

json SummaryToJson(const control::ClosedLoopSummary& s, const TrackFlags& o,
                   const Scenario& scenario, std::optional<double> nominal,
                   std::optional<double> tracked_duration) {
  json completion = nullptr;
  if (s.succeeded > 0) {
    completion = {
        {"median", s.completion_median}, {"p90", s.completion_p90}, {"max", s.completion_max}};
  }
  // What the controller counted of its own work (the re-planner's solves), when it counts any.
  json counts = nullptr;
  if (!s.tally.counts.empty()) {
    counts = json::object();
    for (const auto& [name, n] : s.tally.counts)
      counts[name] = n;
  }
  json solves = nullptr;
  if (s.tally.Solves() > 0) {
    solves = {{"count", s.tally.Solves()},
              {"p50", 1e3 * s.tally.SolveTimeQuantile(0.5)},
              {"p99", 1e3 * s.tally.SolveTimeQuantile(0.99)}};
  }
  return {{"controller", s.controller},
          {"cells", s.cells},
          {"first_cell", o.first_cell},
          {"seed", o.seed},
          {"succeeded", s.succeeded},
          {"success_fraction", s.success_fraction},
          {"success_ci95", {s.success_ci95[0], s.success_ci95[1]}},
          {"failures",
           {{"missed_waypoint", s.missed_waypoint},
            {"collision", s.collision},
            {"chamber", s.chamber},
            {"timeout", s.timeout}}},
          {"completion_time_s", completion},
          {"nominal_duration_s", nominal ? json(*nominal) : json(nullptr)},
          {"tracked_plan_duration_s", tracked_duration ? json(*tracked_duration) : json(nullptr)},
          {"deadline_s", s.deadline},
          {"clipped_ticks", s.clipped_ticks},
          {"ticks", s.ticks},
          {"update_time_us", {{"p50", s.update_p50_us}, {"p99", s.update_p99_us}}},
          {"controller_counts", counts},
          {"background_solve_ms", solves},
          {"wall_time_s", s.wall_time},
          {"plant", PlantJson(scenario.plant)},
          {"scenario", ScenarioGeometryJson(scenario)}};
}

int RunTrack(const TrackFlags& o) {
  if (!control::IsControllerName(o.controller)) {
    throw UsageError("--controller must be open-loop, point, tracking or receding-horizon, got '" +
                     o.controller + "'");
  }
  if (o.cells < 1 || o.cells > 1'000'000) throw UsageError("--cells must be in [1, 1000000]");
  if (o.first_cell < 0 || o.first_cell > 1'000'000'000) {
    throw UsageError("--first-cell must be in [0, 1000000000]");
  }
  if (o.threads < 0 || o.threads > 1024) throw UsageError("--threads must be in [0, 1024]");
  if (o.track_files && o.trajectory_every < 1) {
    throw UsageError("--track-files needs --trajectory-every >= 1 (the ticks each track keeps)");
  }
  if (o.trajectory_every < 0) {
    throw UsageError("--trajectory-every must be >= 0 ticks (0 writes no trajectories.csv)");
  }
  if (!o.schedule.empty() && o.controller == "point") {
    throw UsageError("--schedule is for --controller open-loop, tracking or receding-horizon");
  }
  if (!(std::isfinite(o.replan_period_ms) && o.replan_period_ms >= 1.0 &&
        o.replan_period_ms <= 60000.0)) {
    throw UsageError("--replan-period-ms must be in [1, 60000]");
  }
  if (o.judge_margin_sigmas &&
      !(std::isfinite(*o.judge_margin_sigmas) && *o.judge_margin_sigmas >= 0.0 &&
        *o.judge_margin_sigmas <= 100.0)) {
    throw UsageError("--judge-margin-sigmas must be in [0, 100]");
  }
  if (o.lag_settling_ms && !(std::isfinite(*o.lag_settling_ms) && *o.lag_settling_ms >= 0.0 &&
                             *o.lag_settling_ms <= 10000.0)) {
    throw UsageError("--lag-settling-ms must be in [0, 10000]");
  }
  if (o.torque_margin &&
      !(std::isfinite(*o.torque_margin) && *o.torque_margin >= 0.0 && *o.torque_margin <= 10.0)) {
    throw UsageError("--torque-margin must be in [0, 10]");
  }
  if (o.obstacle_torque_margin &&
      !(std::isfinite(*o.obstacle_torque_margin) && *o.obstacle_torque_margin >= 0.0 &&
        *o.obstacle_torque_margin <= 10.0)) {
    throw UsageError("--obstacle-torque-margin must be in [0, 10]");
  }
  if (!(std::isfinite(o.warm_start_capture_um) && o.warm_start_capture_um >= 0.0 &&
        o.warm_start_capture_um <= 10000.0)) {
    throw UsageError("--warm-start-capture-um must be in [0, 10000] um");
  }
  if (o.torque_prior_sigma && !(std::isfinite(*o.torque_prior_sigma) &&
                                *o.torque_prior_sigma >= 0.0 && *o.torque_prior_sigma < 1.0)) {
    throw UsageError("--torque-prior-sigma must be in [0, 1)");
  }
  Scenario scenario = LoadScenario(o.scenario);
  ApplyPlantFlags(o, scenario);
  StagedDirectory out(o.out);  // checked before any work
  const bool tracked = o.controller == "tracking" || o.controller == "receding-horizon";

  // The nominal plan: what open-loop plays, and the duration every controller is compared with.
  std::optional<FieldSchedule> schedule;
  std::optional<double> nominal;
  if (!o.schedule.empty()) {
    schedule = LoadSchedule(o.schedule);
    nominal = schedule->Duration();
  } else {
    const planners::PlanResult plan = planners::Plan(scenario, planners::PlanOptions{});
    if (plan.summary.IsSuccess()) {
      nominal = plan.schedule.Duration();
      if (!tracked) schedule = plan.schedule;
      std::cout << "nominal plan: " << plan.summary.BriefReport() << "\n";
    } else if (o.controller == "open-loop") {
      std::cerr << "galvaplan track: failed: no nominal plan to play (" << plan.summary.message
                << "); give one with --schedule; nothing was written to " << o.out << "\n";
      return kExitJobFailed;
    } else {
      std::cout << "nominal plan: none (" << plan.summary.message << ")\n";
    }
  }
  // The plan a tracker follows keeps a reserve (tracking.hpp); when the planner cannot find one
  // with the default reserve, half of it, then none.
  control::TrackingReserve reserve = control::DefaultReserve(o.controller);
  if (tracked && !schedule) {
    control::TrackingReserve full = control::DefaultReserve(o.controller);
    if (o.reserve_clearance_um) full.clearance = *o.reserve_clearance_um * 1e-6;
    if (o.reserve_turn) full.turn_reserve = *o.reserve_turn;
    if (o.reserve_waypoint) full.waypoint_fraction = *o.reserve_waypoint;
    if (o.reserve_rate) full.rate_reserve = *o.reserve_rate;
    if (o.reserve_min_field) full.min_field_fraction = *o.reserve_min_field;
    if (o.reserve_turn_rate) full.turn_rate_reserve = *o.reserve_turn_rate;
    try {
      full.Validate();
    } catch (const std::invalid_argument& e) {
      throw UsageError(std::string("--reserve-*: ") + e.what());
    }
    std::string report;
    const control::RelaxedPlan followed = control::PlanWithRelaxedReserves(
        scenario, full,
        [&report, &o](const Scenario& reserved,
                      std::string& message) -> std::optional<model::FieldSchedule> {
          Scenario s = reserved;  // through the plant's lag with --plan-with-lag
          if (o.plan_with_lag) s.planned_response_lag = s.plant.response_lag;
          const planners::PlanResult plan = planners::Plan(s, planners::PlanOptions{});
          if (!plan.summary.IsSuccess()) {
            message = plan.summary.message;
            return std::nullopt;
          }
          report = plan.summary.BriefReport();
          return plan.schedule;
        });
    if (!followed.schedule) {
      std::cerr << "galvaplan track: failed: no plan to track (" << followed.message
                << "); give one with --schedule; nothing was written to " << o.out << "\n";
      return kExitJobFailed;
    }
    schedule = followed.schedule;
    reserve = followed.reserve;
    std::cout << "plan to track (turn reserve " << reserve.turn_reserve << ", turn-rate reserve "
              << reserve.turn_rate_reserve << ", rate reserve " << reserve.rate_reserve;
    if (o.plan_with_lag && scenario.plant.response_lag > 0.0) {
      std::cout << ", through the " << 1e3 * scenario.plant.response_lag << " ms lag";
    }
    std::cout << "): " << report << "\n";
  }
  std::optional<double> tracked_duration;
  if (tracked) tracked_duration = schedule->Duration();

  control::ControllerSettings settings;
  settings.reserve = reserve;
  settings.replan_period = o.replan_period_ms * 1e-3;
  settings.plan_with_sway = !o.no_sway_planning;
  settings.plan_with_estimated_cell = !o.no_estimated_cell;
  settings.try_other_side = !o.no_other_side;
  settings.torque_margin = o.torque_margin;
  settings.obstacle_torque_margin = o.obstacle_torque_margin;
  settings.warm_start_capture = 1e-6 * o.warm_start_capture_um;
  settings.judge_margin_sigmas = o.judge_margin_sigmas;
  settings.return_to_missed = !o.no_return_to_missed;
  settings.plan_with_lag = o.plan_with_lag;
  settings.lag_aware_feedback = !o.no_lag_aware_feedback;
  if (o.field_ahead_only && o.field_side == "plan") {
    throw UsageError("--field-ahead-only contradicts --field-side plan");
  }
  if (o.field_ahead_only) {
    settings.follow_plans_field_side = false;
  } else if (!o.field_side.empty()) {
    settings.follow_plans_field_side = o.field_side == "plan";
  }
  if (!o.blind_field.empty()) settings.blind_field_along_route = o.blind_field == "route";
  settings.replan_from_acting_field = !o.replan_from_commanded_field;
  if (o.lag_settling_ms) settings.lag_settling_time = 1e-3 * *o.lag_settling_ms;
  settings.torque_scale_sigma = o.torque_prior_sigma;
  const control::ControllerFactory factory = control::MakeControllerFactory(
      o.controller, scenario, schedule ? &*schedule : nullptr, settings);

  const std::string summary_path = out.Stage("summary.json");
  const std::string trajectories_path =
      o.trajectory_every > 0 ? out.Stage("trajectories.csv") : std::string();
  const std::string cells_path = out.Stage("cells.csv");
  std::ofstream cells(cells_path);
  cells << "cell,outcome,time_s,waypoints_reached,clipped_ticks,start_x_um,start_y_um,"
           "start_heading_deg,sway_phase_deg,sway_omega_rad_per_s,sway_amplitude,beta_factor,"
           "f0n_factor,length_factor,width_factor\n";
  const std::string paths_path = out.Scratch("paths.csv");
  std::ofstream trajectories;
  if (!trajectories_path.empty()) {
    trajectories.open(trajectories_path);
    trajectories << "cell,t_s,X_um,Y_um,phi_deg,Ex_V_per_cm,Ey_V_per_cm\n";
  }
  std::ofstream paths(paths_path);
  paths << "cell,succeeded,X_um,Y_um\n";
  constexpr int kPlottedCells = 1000;  // the plot shows the first cells, every 10 ms
  char line[256];

  control::ClosedLoopOptions options;
  options.cells = o.cells;
  options.first_cell = o.first_cell;
  options.seed = o.seed;
  options.threads = o.threads;
  // Ticks are recorded for trajectories.csv, else every 10 ms for the plot.
  const int ticks_per_10ms = std::max(1, static_cast<int>(0.01 * scenario.plant.actuator_rate));
  options.trajectory_stride =
      o.trajectory_every > 0 ? o.trajectory_every : (o.no_plot ? 0 : ticks_per_10ms);
  const int plot_stride = std::max(1, ticks_per_10ms / std::max(1, options.trajectory_stride));
  ProgressBar bar;
  options.progress = [&](int done, int total) { bar.Update(done, total); };
  options.on_cell = [&](const control::CellRecord& r) {
    {
      // What the plant drew for the cell, beside how it ended: the mismatch as factors of the
      // scenario's cell, the sway as drawn (phase in [0, 360)°), the true start.
      const model::PlantCell& c = r.cell;
      const model::CellParameters& nominal_cell = scenario.cell;
      char row[512];
      std::snprintf(row, sizeof row,
                    "%d,%s,%.6f,%zu,%ld,%.6f,%.6f,%.6f,%.6f,%.8g,%.8g,%.8g,%.8g,%.8g,%.8g\n",
                    r.index, control::OutcomeName(r.outcome), r.time, r.waypoints_reached,
                    r.clipped_ticks, units::ToMicrometres(c.start.x),
                    units::ToMicrometres(c.start.y), units::ToDegrees(c.start.heading),
                    units::ToDegrees(c.sway_parameters.phase), c.sway_parameters.angular_velocity,
                    c.sway_parameters.amplitude_y / c.sway_parameters.amplitude_x,
                    c.cell.beta / nominal_cell.beta, c.cell.f0n / nominal_cell.f0n,
                    c.cell.half_length / nominal_cell.half_length,
                    c.cell.half_width / nominal_cell.half_width);
      cells << row;
    }
    if (o.track_files) {
      // The cell as a track file (calibration/track.hpp): its true centre and body angle and
      // the applied field at every recorded tick.
      char name[64];
      std::snprintf(name, sizeof name, "track_%06d.csv", r.index);
      calibration::Track t;
      for (const control::TrajectoryRow& row : r.trajectory) {
        t.time.push_back(row.time);
        t.position.emplace_back(row.x, row.y);
        t.body_angle.push_back(row.body_angle);
        t.field.emplace_back(row.ex, row.ey);
      }
      if (t.size() >= 2) {
        std::ofstream tf(out.Stage(name));
        tf << calibration::TrackToCsv(t);
        if (!tf) throw std::runtime_error("cannot write " + out.Target(name));
      }
    }
    if (trajectories.is_open()) {
      for (const control::TrajectoryRow& row : r.trajectory) {
        std::snprintf(line, sizeof line, "%d,%.6f,%.6f,%.6f,%.6f,%.8g,%.8g\n", r.index, row.time,
                      units::ToMicrometres(row.x), units::ToMicrometres(row.y),
                      units::ToDegrees(row.body_angle), units::ToVoltsPerCentimetre(row.ex) + 0.0,
                      units::ToVoltsPerCentimetre(row.ey) + 0.0);
        trajectories << line;
      }
    }
    if (r.index - o.first_cell < kPlottedCells) {
      const int ok = r.outcome == control::Outcome::kSucceeded;
      for (std::size_t k = 0; k < r.trajectory.size(); k += static_cast<std::size_t>(plot_stride)) {
        std::snprintf(line, sizeof line, "%d,%d,%.3f,%.3f\n", r.index, ok,
                      units::ToMicrometres(r.trajectory[k].x),
                      units::ToMicrometres(r.trajectory[k].y));
        paths << line;
      }
    }
  };
  const control::ClosedLoopSummary summary = control::RunClosedLoop(scenario, factory, options);
  std::cout << summary.FullReport();
  if (nominal) {
    std::cout << "  nominal plan " << *nominal << " s";
    if (summary.succeeded > 0)
      std::cout << "; median / nominal " << summary.completion_median / *nominal;
    std::cout << "\n";
  }
  {
    std::ofstream j(summary_path);
    j << SummaryToJson(summary, o, scenario, nominal, tracked_duration).dump(2) << "\n";
    trajectories.close();
    paths.close();
    cells.close();
    if (!j || (!trajectories_path.empty() && !trajectories) || !paths || !cells) {
      throw std::runtime_error("cannot write the outputs in " + o.out);
    }
  }
  if (!o.no_plot) {
    const std::string plot_path = out.Stage("plot.png");
    RunPlotScript("plot_track.py",
                  {"--summary", summary_path, "--paths", paths_path, "--out", plot_path});
  }
  out.Commit();
  std::cout << "outputs: " << o.out << "/summary.json, cells.csv"
            << (trajectories_path.empty() ? "" : ", trajectories.csv")
            << (o.no_plot ? "" : ", plot.png") << "\n";
  return kExitSuccess;
}

}  // namespace

Command AddTrackCommand(CLI::App& parent) {
  auto o = std::make_shared<TrackFlags>();
  CLI::App* app = parent.add_subcommand(
      "track",
      "Closed-loop Monte Carlo: N cells of the scenario's plant (sway, noise, mismatch, start "
      "error, camera, electrodes; the plant: block, or the reference condition) steered by a "
      "controller. Writes DIR/summary.json, cells.csv, trajectories.csv and plot.png.");
  app->add_option("scenario", o->scenario, "scenario file (YAML)")->required();
  app->add_option(
         "--controller", o->controller,
         "open-loop (plays a schedule), point (aims the field at the next waypoint), tracking "
         "(follows a plan) or receding-horizon (re-plans and follows)")
      ->capture_default_str();
  app->add_option("--schedule", o->schedule,
                  "schedule for open-loop (CSV); default: plan the scenario with collocation");
  app->add_option("--cells", o->cells, "number of cells")->capture_default_str();
  app->add_option("--first-cell", o->first_cell,
                  "run the seed's cells from this one on (cells.csv's cell column), e.g. one cell "
                  "of a large run again with --cells 1")
      ->capture_default_str();
  app->add_option("--seed", o->seed, "seed of the run (cell i's draws depend on it and i only)")
      ->check(SeedValidator())
      ->capture_default_str();
  app->add_option("--out", o->out, "output directory")->required();
  app->add_option("--threads", o->threads, "worker threads (0: all cores)")->capture_default_str();
  app->add_option("--trajectory-every", o->trajectory_every,
                  "write every n-th controller tick to trajectories.csv (0: no file)")
      ->capture_default_str();
  app->add_option("--replan-period-ms", o->replan_period_ms,
                  "receding-horizon: time between re-plans [ms]")
      ->capture_default_str();
  app->add_option("--judge-margin-sigmas", o->judge_margin_sigmas,
                  "tracking, receding-horizon: the controller's own judge passes a waypoint only "
                  "this many camera position sigmas inside its disc, and a heading window this "
                  "many angle sigmas inside it (default 0 for tracking, 3 for receding-horizon)");
  app->add_option("--torque-margin", o->torque_margin,
                  "receding-horizon: plan each re-plan for a cell this many standard deviations "
                  "of the torque-scale estimate weaker than estimated (default 0)");
  app->add_option("--obstacle-torque-margin", o->obstacle_torque_margin,
                  "receding-horizon: the same, for the re-plans made while an obstacle stands on "
                  "the straight way to the next waypoint (default 3; the larger margin applies)");
  app->add_option("--warm-start-capture-um", o->warm_start_capture_um,
                  "receding-horizon: a re-plan is warm-started from the previous plan even when "
                  "that, replayed from the cell, passes a waypoint's disc by up to this far [um] "
                  "(default 0: it must reach the disc; 100 halves the median solve time)");
  app->add_option("--torque-prior-sigma", o->torque_prior_sigma,
                  "tracking, receding-horizon: the estimator's initial standard deviation of the "
                  "cell's torque scale (default 0.1; the reference mismatch's cells spread 0.22)");
  app->add_option("--lag-settling-ms", o->lag_settling_ms,
                  "tracking, receding-horizon: with a response lag, lead the command so the field "
                  "the cell acts on would reach the target in this time [ms] (default 50; 0: "
                  "command the target as it is)");
  app->add_option("--field-side", o->field_side,
                  "tracking, receding-horizon: where the plan holds its field behind the body "
                  "axis, aim the tracker's there too (plan: the mirror angle, which turns the cell "
                  "alike) or ahead of the axis (ahead); default: plan for receding-horizon, ahead "
                  "for tracking")
      ->check(CLI::IsMember({"plan", "ahead"}));
  app->add_flag("--field-ahead-only", o->field_ahead_only, "the same as --field-side ahead");
  app->add_option("--blind-field", o->blind_field,
                  "tracking, receding-horizon: the field before the first frame: plan (the plan's "
                  "own) or route (along the route where the plan's would turn one of the sway's "
                  "extreme start axes away from it); default: route for receding-horizon, plan for "
                  "tracking")
      ->check(CLI::IsMember({"plan", "route"}));
  app->add_flag("--no-lag-aware-feedback", o->no_lag_aware_feedback,
                "tracking, receding-horizon: with a response lag, design the LQR without it (the "
                "lead alone)");
  app->add_flag("--replan-from-commanded-field", o->replan_from_commanded_field,
                "receding-horizon: with a response lag, start each re-plan from the field last "
                "commanded instead of the field the cell acts on");
  app->add_flag("--plan-with-lag", o->plan_with_lag,
                "tracking, receding-horizon: make the plan to track (and the re-plans) through the "
                "plant's response lag");
  app->add_flag("--no-return-to-missed", o->no_return_to_missed,
                "tracking, receding-horizon: do not steer a cell back to a waypoint whose disc it "
                "passed by");
  app->add_flag("--no-sway-planning", o->no_sway_planning,
                "receding-horizon: re-plan on the nominal model, without the estimated sway");
  app->add_flag("--no-estimated-cell", o->no_estimated_cell,
                "receding-horizon: re-plan for the nominal cell, without the estimated speed and "
                "torque scales");
  app->add_flag("--no-other-side", o->no_other_side,
                "receding-horizon: re-plan only round the side of an obstacle the guess takes "
                "(by default a re-plan whose first leg passes an obstacle is also solved round "
                "its other side, and the faster plan kept)");
  app->add_flag("--no-plot", o->no_plot, "do not draw plot.png");
  app->add_option("--reserve-clearance-um", o->reserve_clearance_um,
                  "tracking, receding-horizon: the plan's extra clearance from obstacles and walls "
                  "[um] (default 25)");
  app->add_option("--reserve-turn", o->reserve_turn,
                  "tracking, receding-horizon: share of the turning authority the plan keeps "
                  "back as a larger rotational drag (default 0.25; receding-horizon 0.1)");
  app->add_option("--reserve-turn-rate", o->reserve_turn_rate,
                  "tracking, receding-horizon: share of the cell's peak turn rate the plan may "
                  "not use, a bound with the cell's true drag (default 0)");
  app->add_option("--reserve-waypoint", o->reserve_waypoint,
                  "tracking, receding-horizon: the plan reaches waypoints within this fraction "
                  "of their radius (default 0.5)");
  app->add_option("--reserve-rate", o->reserve_rate,
                  "tracking, receding-horizon: share of the field's rate limit the plan keeps "
                  "back (default 0.3)");
  app->add_option("--reserve-min-field", o->reserve_min_field,
                  "tracking, receding-horizon: the plan keeps |E| at least this fraction of "
                  "E_max (default 0.6)");
  app->add_flag("--track-files", o->track_files,
                "also write each cell as DIR/track_NNNNNN.csv (a track file for calibrate: the "
                "true centre, body angle and applied field at every --trajectory-every tick)");
  app->add_option("--sway", o->sway, "plant: paper or none");
  app->add_option("--sway-omega-rad-per-s", o->sway_omega, "plant: the sway's omega [rad/s]");
  app->add_option("--sway-amplitude", o->sway_amplitude, "plant: the sway's V_Ybar / V_Xbar");
  app->add_option("--noise-magnitude", o->noise_magnitude, "plant: brown noise magnitude");
  app->add_option("--mismatch-fraction", o->mismatch_fraction,
                  "plant: beta, f0n, length, width x U[1-m, 1+m]");
  app->add_option("--start-error-um", o->start_error_um, "plant: start position error [um]");
  app->add_option("--start-error-deg", o->start_error_deg, "plant: start heading error [deg]");
  app->add_option("--response-lag-ms", o->response_lag_ms, "plant: field response lag [ms]");
  app->add_option("--camera-hz", o->camera_hz, "plant: camera frame rate [Hz]");
  app->add_option("--camera-latency-ms", o->camera_latency_ms, "plant: camera latency [ms]");
  app->add_option("--position-noise-um", o->position_noise_um, "plant: camera position noise [um]");
  app->add_option("--angle-noise-deg", o->angle_noise_deg, "plant: camera angle noise [deg]");
  app->add_option("--actuator-hz", o->actuator_hz, "plant: electrode update rate [Hz]");
  return {app, [o] { return RunTrack(*o); }};
}

}  // namespace galvaplan::cli
