// galvaplan._galvaplan: the library's pipeline for Python (pybind11). The package galvaplan
// (python/galvaplan/__init__.py) wraps these functions; users import that.
//
// Conventions at this edge are the files' and the command line's: times in s, positions in µm,
// angles in degrees, fields in V/cm; arrays are numpy float64, one row per sample. Bad input
// raises ValueError with the message the command line prints; long calls release the GIL.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <memory>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "galvaplan/calibration/calibration.hpp"
#include "galvaplan/calibration/track.hpp"
#include "galvaplan/control/baselines.hpp"
#include "galvaplan/control/closed_loop.hpp"
#include "galvaplan/control/controllers.hpp"
#include "galvaplan/control/receding_horizon.hpp"
#include "galvaplan/control/tracking.hpp"
#include "galvaplan/model/field_schedule.hpp"
#include "galvaplan/model/integrators.hpp"
#include "galvaplan/model/scenario_reader.hpp"
#include "galvaplan/model/units.hpp"
#include "galvaplan/model/verification.hpp"
#include "galvaplan/planners/pipeline.hpp"
#include "outputs.hpp"

namespace py = pybind11;
using namespace galvaplan;

namespace {

constexpr double kDeg = 180.0 / std::numbers::pi;

struct PyScenario {
  model::Scenario scenario;
  std::string source;
};

// A scenario from a Scenario object, a path, or a dict (sent through JSON, which is YAML).
model::Scenario ToScenario(const py::handle& h) {
  if (py::isinstance<PyScenario>(h)) return h.cast<const PyScenario&>().scenario;
  if (py::isinstance<py::dict>(h)) {
    const std::string text = py::module_::import("json").attr("dumps")(h).cast<std::string>();
    return model::ParseScenario(text, "<dict>");
  }
  if (py::isinstance<py::str>(h) || py::hasattr(h, "__fspath__")) {
    return model::ReadScenarioFile(py::str(py::module_::import("os").attr("fspath")(h)));
  }
  throw py::type_error("scenario: expected a galvaplan.Scenario, a path or a dict");
}

using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

// A schedule from an (n, 3) array of t_s, Ex_V_per_cm, Ey_V_per_cm.
model::FieldSchedule ToSchedule(const Array& a) {
  if (a.ndim() != 2 || a.shape(1) != 3 || a.shape(0) < 1) {
    throw std::invalid_argument(
        "schedule: expected an (n, 3) array of t_s, Ex_V_per_cm, "
        "Ey_V_per_cm with n >= 1");
  }
  std::vector<model::FieldSchedule::Row> rows;
  auto r = a.unchecked<2>();
  for (py::ssize_t i = 0; i < a.shape(0); ++i) {
    rows.push_back({r(i, 0), model::FieldVector(model::units::FromVoltsPerCentimetre(r(i, 1)),
                                                model::units::FromVoltsPerCentimetre(r(i, 2)))});
  }
  return model::FieldSchedule(std::move(rows));
}

py::array_t<double> FromSchedule(const model::FieldSchedule& s) {
  py::array_t<double> out({static_cast<py::ssize_t>(s.rows().size()), py::ssize_t{3}});
  auto w = out.mutable_unchecked<2>();
  for (std::size_t i = 0; i < s.rows().size(); ++i) {
    const auto& row = s.rows()[i];
    w(i, 0) = row.time;
    w(i, 1) = model::units::ToVoltsPerCentimetre(row.field.x());
    w(i, 2) = model::units::ToVoltsPerCentimetre(row.field.y());
  }
  return out;
}

template <typename State>
py::array_t<double> FromTrajectory(const model::SimulationResult<State>& r, int heading_index) {
  py::array_t<double> out({static_cast<py::ssize_t>(r.times.size()), py::ssize_t{4}});
  auto w = out.mutable_unchecked<2>();
  for (std::size_t i = 0; i < r.times.size(); ++i) {
    w(i, 0) = r.times[i];
    w(i, 1) = model::units::ToMicrometres(r.states[i][0]);
    w(i, 2) = model::units::ToMicrometres(r.states[i][1]);
    w(i, 3) = r.states[i][heading_index] * kDeg;
  }
  return out;
}

py::object Json(const nlohmann::json& j) {
  return py::module_::import("json").attr("loads")(j.dump());
}

py::dict Plan(const py::handle& scenario_h, const std::string& method, std::uint64_t seed,
              int horizon_waypoints) {
  const model::Scenario scenario = ToScenario(scenario_h);
  planners::PlanOptions options;
  if (!planners::ParseMethod(method, &options.method)) {
    throw std::invalid_argument("method must be collocation, ompl or ompl+collocation, got '" +
                                method.substr(0, 60) + "'");
  }
  options.kinodynamic.seed = seed;
  options.horizon_waypoints = horizon_waypoints;
  options.Validate();
  planners::PlanResult r;
  {
    py::gil_scoped_release release;
    r = planners::Plan(scenario, options);
  }
  py::dict out;
  out["success"] = r.summary.IsSuccess();
  out["message"] = r.summary.message;
  out["schedule"] = FromSchedule(r.schedule);
  out["trajectory"] = FromTrajectory(r.verification.trajectory, model::FullDynamics::kHeading);
  cli::PlanInfo info{planners::MethodName(r.summary.method),
                     r.summary.IsSuccess() ? "success" : "failed", r.summary.solve_time,
                     r.summary.iterations};
  out["summary"] = r.schedule.empty()
                       ? py::object(py::dict())
                       : Json(cli::SummaryJson(scenario, r.schedule, r.verification, info));
  return out;
}

py::dict Verify(const py::handle& scenario_h, const Array& schedule_a) {
  const model::Scenario scenario = ToScenario(scenario_h);
  const model::FieldSchedule schedule = ToSchedule(schedule_a);
  model::VerificationReport report;
  {
    py::gil_scoped_release release;
    report = model::VerifySchedule(scenario, schedule, model::VerificationOptions{});
  }
  py::dict out;
  out["passed"] = report.passed;
  out["trajectory"] = FromTrajectory(report.trajectory, model::FullDynamics::kHeading);
  out["summary"] = Json(cli::SummaryJson(scenario, schedule, report,
                                         {"given", report.passed ? "success" : "failed", 0.0, 0}));
  return out;
}

py::array_t<double> Simulate(const py::handle& scenario_h, const Array& schedule_a,
                             const std::string& model_name, double rate_hz, double duration_s) {
  const model::Scenario scenario = ToScenario(scenario_h);
  const model::FieldSchedule schedule = ToSchedule(schedule_a);
  if (model_name != "full" && model_name != "overdamped") {
    throw std::invalid_argument("model must be 'full' or 'overdamped', got '" +
                                model_name.substr(0, 60) + "'");
  }
  if (!(std::isfinite(rate_hz) && rate_hz > 0.0 && rate_hz <= 1e5)) {
    throw std::invalid_argument("rate_hz must be in (0, 1e5]");
  }
  model::SimulationOptions so;
  so.duration = duration_s > 0.0 ? duration_s : schedule.Duration();
  if (!(std::isfinite(so.duration) && so.duration > 0.0 && so.duration <= 1e5)) {
    throw std::invalid_argument("the schedule has length 0; give duration_s in (0, 1e5]");
  }
  so.output_interval = 1.0 / rate_hz;
  if (so.duration / so.output_interval > 5e6) {
    throw std::invalid_argument("rate_hz gives more than 5e6 rows; lower it");
  }
  py::gil_scoped_release release;
  if (model_name == "full") {
    const model::ExponentialIntegrator sim{model::FullDynamics(scenario.cell)};
    const auto r = sim.Simulate(
        model::FullDynamics::AtRest(scenario.start.x, scenario.start.y, scenario.start.heading),
        schedule, so);
    py::gil_scoped_acquire acquire;
    return FromTrajectory(r, model::FullDynamics::kHeading);
  }
  const model::AdaptiveIntegrator sim{model::OverdampedDynamics(scenario.cell)};
  const auto r =
      sim.Simulate({scenario.start.x, scenario.start.y, scenario.start.heading}, schedule, so);
  py::gil_scoped_acquire acquire;
  return FromTrajectory(r, model::OverdampedDynamics::kHeading);
}

py::dict Track(const py::handle& scenario_h, const std::string& controller, int cells,
               std::uint64_t seed, int threads, const std::optional<Array>& schedule_a,
               double replan_period_ms, std::optional<double> torque_margin,
               std::optional<double> obstacle_torque_margin, bool try_other_side,
               bool plan_with_sway, bool plan_with_estimated_cell, bool return_to_missed,
               std::optional<double> judge_margin_sigmas, std::optional<double> torque_scale_sigma,
               double warm_start_capture_um, std::optional<double> lag_settling_ms,
               bool lag_aware_feedback, bool replan_from_acting_field, bool plan_with_lag,
               std::optional<bool> follow_plans_field_side,
               std::optional<bool> blind_field_along_route, int first_cell) {
  const model::Scenario scenario = ToScenario(scenario_h);
  if (!control::IsControllerName(controller)) {
    throw std::invalid_argument(
        "controller must be open-loop, point, tracking or receding-horizon, got '" +
        controller.substr(0, 60) + "'");
  }
  control::ClosedLoopOptions options;
  options.cells = cells;
  options.first_cell = first_cell;
  options.seed = seed;
  options.threads = threads;
  options.Validate();
  std::optional<model::FieldSchedule> schedule;
  if (schedule_a) schedule = ToSchedule(*schedule_a);
  // The settings are validated (named in the error) before any planning.
  control::ControllerSettings settings;
  settings.replan_period = replan_period_ms * 1e-3;
  settings.torque_margin = torque_margin;
  settings.obstacle_torque_margin = obstacle_torque_margin;
  settings.try_other_side = try_other_side;
  settings.plan_with_sway = plan_with_sway;
  settings.plan_with_estimated_cell = plan_with_estimated_cell;
  settings.return_to_missed = return_to_missed;
  settings.judge_margin_sigmas = judge_margin_sigmas;
  settings.torque_scale_sigma = torque_scale_sigma;
  settings.warm_start_capture = warm_start_capture_um * 1e-6;
  if (lag_settling_ms) settings.lag_settling_time = *lag_settling_ms * 1e-3;
  settings.lag_aware_feedback = lag_aware_feedback;
  settings.replan_from_acting_field = replan_from_acting_field;
  settings.plan_with_lag = plan_with_lag;
  settings.follow_plans_field_side = follow_plans_field_side;
  settings.blind_field_along_route = blind_field_along_route;
  const model::FieldSchedule validation_plan;
  control::MakeControllerFactory(controller, scenario, &validation_plan, settings);
  py::gil_scoped_release release;
  const bool tracked = controller == "tracking" || controller == "receding-horizon";
  if (!schedule && controller == "open-loop") {
    const planners::PlanResult plan = planners::Plan(scenario);
    if (!plan.summary.IsSuccess())
      throw std::runtime_error("no plan to play: " + plan.summary.message);
    schedule = plan.schedule;
  }
  // The plan a tracker follows keeps the controller's reserve; when the planner cannot find one
  // with it, half of it, then none (as galvaplan track does).
  if (!schedule && tracked) {
    const control::RelaxedPlan followed = control::PlanWithRelaxedReserves(
        scenario, control::DefaultReserve(controller),
        [plan_with_lag](const model::Scenario& reserved,
                        std::string& message) -> std::optional<model::FieldSchedule> {
          model::Scenario s = reserved;  // through the plant's lag with plan_with_lag
          if (plan_with_lag) s.planned_response_lag = s.plant.response_lag;
          const planners::PlanResult plan = planners::Plan(s);
          if (!plan.summary.IsSuccess()) {
            message = plan.summary.message;
            return std::nullopt;
          }
          return plan.schedule;
        });
    if (!followed.schedule) throw std::runtime_error("no plan to track: " + followed.message);
    schedule = followed.schedule;
    settings.reserve = followed.reserve;
  }
  const control::ControllerFactory factory = control::MakeControllerFactory(
      controller, scenario, schedule ? &*schedule : nullptr, settings);
  const control::ClosedLoopSummary s = control::RunClosedLoop(scenario, factory, options);
  py::gil_scoped_acquire acquire;
  py::dict out;
  out["controller"] = s.controller;
  out["cells"] = s.cells;
  out["seed"] = seed;
  out["succeeded"] = s.succeeded;
  out["success_fraction"] = s.success_fraction;
  out["success_ci95"] = py::make_tuple(s.success_ci95[0], s.success_ci95[1]);
  py::dict failures;
  failures["missed_waypoint"] = s.missed_waypoint;
  failures["collision"] = s.collision;
  failures["chamber"] = s.chamber;
  failures["timeout"] = s.timeout;
  out["failures"] = failures;
  if (s.succeeded > 0) {
    py::dict completion;
    completion["median"] = s.completion_median;
    completion["p90"] = s.completion_p90;
    completion["max"] = s.completion_max;
    out["completion_time_s"] = completion;
  } else {
    out["completion_time_s"] = py::none();
  }
  out["plan_duration_s"] = schedule ? py::object(py::float_(schedule->Duration())) : py::none();
  out["clipped_ticks"] = s.clipped_ticks;
  out["ticks"] = s.ticks;
  // What the controller counted of its own work (the re-planner's solves); None for one that
  // counts nothing. Counts only: solve times are the machine's, not the run's.
  if (s.tally.counts.empty()) {
    out["controller_counts"] = py::none();
  } else {
    py::dict counts;
    for (const auto& [name, n] : s.tally.counts)
      counts[py::str(name)] = n;
    out["controller_counts"] = counts;
  }
  return out;
}

calibration::Track ToTrack(const py::handle& h, std::size_t index) {
  if (py::isinstance<py::str>(h) || py::hasattr(h, "__fspath__")) {
    return calibration::ReadTrackFile(py::str(py::module_::import("os").attr("fspath")(h)));
  }
  const Array a = h.cast<Array>();
  if (a.ndim() != 2 || (a.shape(1) != 5 && a.shape(1) != 6)) {
    throw std::invalid_argument("track " + std::to_string(index) +
                                ": expected a path or an (n, 6) array of t_s, X_um, Y_um, "
                                "phi_deg, Ex_V_per_cm, Ey_V_per_cm (or (n, 5) without phi_deg)");
  }
  const bool angle = a.shape(1) == 6;
  calibration::Track t;
  t.name = "track " + std::to_string(index);
  auto r = a.unchecked<2>();
  for (py::ssize_t i = 0; i < a.shape(0); ++i) {
    t.time.push_back(r(i, 0));
    t.position.emplace_back(model::units::FromMicrometres(r(i, 1)),
                            model::units::FromMicrometres(r(i, 2)));
    if (angle) t.body_angle.push_back(r(i, 3) / kDeg);
    const int f = angle ? 4 : 3;
    t.field.emplace_back(model::units::FromVoltsPerCentimetre(r(i, f)),
                         model::units::FromVoltsPerCentimetre(r(i, f + 1)));
  }
  t.Validate();
  return t;
}

py::dict Calibrate(const py::list& tracks_l, const std::vector<std::string>& fit,
                   const py::object& cell_scenario, const std::string& algorithm,
                   const std::string& loss, double position_noise_um, double angle_noise_deg,
                   bool sway) {
  std::vector<calibration::Track> tracks;
  for (std::size_t i = 0; i < tracks_l.size(); ++i)
    tracks.push_back(ToTrack(tracks_l[i], i));
  calibration::CalibrationOptions o;
  o.fit.clear();
  for (const std::string& name : fit) {
    const auto p = calibration::ParameterFromName(name);
    if (!p) throw std::invalid_argument("fit: unknown parameter '" + name.substr(0, 60) + "'");
    o.fit.push_back(*p);
  }
  const auto algorithm_value = calibration::AlgorithmFromName(algorithm);
  if (!algorithm_value) {
    throw std::invalid_argument("algorithm must be lbfgs, slsqp, mma or bobyqa, got '" +
                                algorithm.substr(0, 60) + "'");
  }
  o.algorithm = *algorithm_value;
  const auto loss_value = calibration::LossFromName(loss);
  if (!loss_value) {
    throw std::invalid_argument("loss must be squared, huber or soft-l1, got '" +
                                loss.substr(0, 60) + "'");
  }
  o.loss = *loss_value;
  o.position_noise = position_noise_um * 1e-6;
  o.angle_noise = angle_noise_deg / kDeg;
  o.track_model.sway = sway;
  model::CellParameters initial;
  if (!cell_scenario.is_none()) initial = ToScenario(cell_scenario).cell;
  calibration::CalibrationSummary s;
  {
    py::gil_scoped_release release;
    s = calibration::Calibrate(tracks, initial, o);
  }
  py::dict out;
  out["converged"] = s.IsConverged();
  out["status"] = s.status;
  out["message"] = s.message;
  out["algorithm"] = s.algorithm;
  py::dict parameters;
  for (const auto& f : s.parameters) {
    py::dict p;
    p["value"] = f.value;
    p["std_error"] = f.std_error;
    p["initial"] = f.initial;
    parameters[py::str(f.name)] = p;
  }
  out["parameters"] = parameters;
  py::array_t<double> corr({static_cast<py::ssize_t>(s.correlation.rows()),
                            static_cast<py::ssize_t>(s.correlation.cols())});
  auto w = corr.mutable_unchecked<2>();
  for (Eigen::Index a = 0; a < s.correlation.rows(); ++a)
    for (Eigen::Index b = 0; b < s.correlation.cols(); ++b)
      w(a, b) = s.correlation(a, b);
  out["correlation"] = corr;
  py::list rms;
  for (const auto& t : s.tracks)
    rms.append(t.rms_position_residual * 1e6);
  out["rms_residual_um"] = rms;
  out["evaluations"] = s.evaluations;
  out["warnings"] = s.warnings;
  out["solve_time_s"] = s.solve_time;
  return out;
}

}  // namespace

PYBIND11_MODULE(_galvaplan, m) {
  m.doc() = "galvaplan: electric-field schedules that steer a Paramecium cell (Ogawa et al. 2006)";
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const model::ScenarioError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const model::ScheduleError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const calibration::TrackError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const std::invalid_argument& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    }
  });
  py::class_<PyScenario>(m, "Scenario", "A validated scenario (read_scenario makes one).")
      .def_property_readonly("waypoints",
                             [](const PyScenario& s) { return s.scenario.waypoints.size(); })
      .def_property_readonly("source", [](const PyScenario& s) { return s.source; })
      .def("__repr__", [](const PyScenario& s) {
        return "<galvaplan.Scenario " + s.source + ", " +
               std::to_string(s.scenario.waypoints.size()) + " waypoints>";
      });
  m.def(
      "read_scenario",
      [](const py::handle& h) {
        PyScenario s{ToScenario(h),
                     py::isinstance<py::dict>(h) ? "<dict>" : std::string(py::str(h))};
        return s;
      },
      py::arg("path_or_dict"));
  m.def("plan", &Plan, py::arg("scenario"), py::arg("method") = "collocation", py::arg("seed") = 1,
        py::arg("horizon_waypoints") = 3);
  m.def("verify", &Verify, py::arg("scenario"), py::arg("schedule"));
  m.def("simulate", &Simulate, py::arg("scenario"), py::arg("schedule"), py::arg("model") = "full",
        py::arg("rate_hz") = 1000.0, py::arg("duration_s") = 0.0);
  m.def("track", &Track, py::arg("scenario"), py::arg("controller") = "point",
        py::arg("cells") = 200, py::arg("seed") = 1, py::arg("threads") = 0,
        py::arg("schedule") = py::none(), py::arg("replan_period_ms") = 100.0,
        py::arg("torque_margin") = py::none(), py::arg("obstacle_torque_margin") = py::none(),
        py::arg("try_other_side") = true, py::arg("plan_with_sway") = true,
        py::arg("plan_with_estimated_cell") = true, py::arg("return_to_missed") = true,
        py::arg("judge_margin_sigmas") = py::none(), py::arg("torque_scale_sigma") = py::none(),
        py::arg("warm_start_capture_um") = 0.0, py::arg("lag_settling_ms") = py::none(),
        py::arg("lag_aware_feedback") = true, py::arg("replan_from_acting_field") = true,
        py::arg("plan_with_lag") = false, py::arg("follow_plans_field_side") = py::none(),
        py::arg("blind_field_along_route") = py::none(), py::arg("first_cell") = 0);
  m.def("calibrate", &Calibrate, py::arg("tracks"),
        py::arg("fit") = std::vector<std::string>{"beta_m_per_V", "f0n_N_per_m", "delta"},
        py::arg("cell") = py::none(), py::arg("algorithm") = "lbfgs", py::arg("loss") = "squared",
        py::arg("position_noise_um") = 2.0, py::arg("angle_noise_deg") = 2.0,
        py::arg("sway") = false);
}
