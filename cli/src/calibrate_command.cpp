// galvaplan calibrate TRACK.csv... --fit NAMES [--cell SCENARIO.yaml] [--algorithm A] --out DIR:
// fits the cell's parameters to tracked trajectories (calibration/calibration.hpp). Writes
// DIR/cell.yaml (a cell: block ready to paste into a scenario), DIR/summary.json and
// DIR/fit.png, all or none. Exit 0 converged, 1 not converged, 2 bad input.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <iostream>
#include <memory>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "cli_common.hpp"
#include "commands.hpp"
#include "galvaplan/calibration/calibration.hpp"
#include "galvaplan/model/units.hpp"
#include "inputs.hpp"
#include "outputs.hpp"
#include "plotting.hpp"
#include "staged_directory.hpp"

namespace galvaplan::cli {
namespace {

using calibration::CalibrationOptions;
using nlohmann::json;

struct CalibrateFlags {
  std::vector<std::string> tracks;
  std::string fit = "beta_m_per_V,f0n_N_per_m,delta";
  std::string cell;  // a scenario whose cell: block is the initial cell
  std::string algorithm = "lbfgs";
  std::string loss = "squared";
  double loss_scale = 3.0;
  double position_noise_um = 2.0;
  double angle_noise_deg = 2.0;
  double response_lag_ms = 0.0;
  bool sway = false;
  double sway_omega = 2.0;
  double sway_amplitude = 1.0;
  int max_evaluations = 3000;
  int threads = 0;
  std::string out;
  bool no_plot = false;
};

std::vector<calibration::Parameter> ParseFit(const std::string& list) {
  std::vector<calibration::Parameter> fit;
  std::stringstream in(list);
  std::string name;
  while (std::getline(in, name, ',')) {
    const auto p = calibration::ParameterFromName(name);
    if (!p) {
      throw UsageError(
          "--fit: unknown parameter '" + name.substr(0, 60) +
          "'; expected some of beta_m_per_V, f0n_N_per_m, delta, length_um, "
          "width_um, boundary_offset_um, response_lag_ms, sway_omega_rad_per_s, sway_amplitude");
    }
    for (calibration::Parameter q : fit)
      if (q == *p) throw UsageError("--fit: '" + name + "' given twice");
    fit.push_back(*p);
  }
  if (fit.empty()) throw UsageError("--fit: at least one parameter");
  return fit;
}

double Displayed(const std::string& name, double si) {
  if (name == "length_um" || name == "width_um" || name == "boundary_offset_um") return si * 1e6;
  if (name == "response_lag_ms") return si * 1e3;
  return si;
}

std::string CellYaml(const model::CellParameters& c, const calibration::TrackModel& m) {
  std::ostringstream os;
  os.precision(9);
  os << "# The fitted cell (galvaplan calibrate): paste into a scenario.\n"
     << "cell:\n"
     << "  length_um: " << 2.0 * c.half_length * 1e6 << "\n"
     << "  width_um: " << 2.0 * c.half_width * 1e6 << "\n"
     << "  boundary_offset_um: " << c.boundary_offset * 1e6 << "\n"
     << "  viscosity_Pa_s: " << c.viscosity << "\n"
     << "  density_kg_per_m3: " << c.density << "\n"
     << "  beta_m_per_V: " << c.beta << "\n"
     << "  f0n_N_per_m: " << c.f0n << "\n"
     << "  delta: " << c.delta << "\n";
  if (m.response_lag > 0.0 || m.sway) {
    os << "# The plant's (plant: block):";
    if (m.response_lag > 0.0) os << " response_lag_ms: " << m.response_lag * 1e3;
    if (m.sway) {
      os << " sway_omega_rad_per_s: " << m.sway_angular_velocity
         << " sway_amplitude: " << m.sway_amplitude;
    }
    os << "\n";
  }
  return os.str();
}

int RunCalibrate(const CalibrateFlags& o) {
  CalibrationOptions options;
  options.fit = ParseFit(o.fit);
  const auto algorithm = calibration::AlgorithmFromName(o.algorithm);
  if (!algorithm) {
    throw UsageError("--algorithm must be lbfgs, slsqp, mma or bobyqa, got '" +
                     o.algorithm.substr(0, 60) + "'");
  }
  options.algorithm = *algorithm;
  const auto loss = calibration::LossFromName(o.loss);
  if (!loss) {
    throw UsageError("--loss must be squared, huber or soft-l1, got '" + o.loss.substr(0, 60) +
                     "'");
  }
  options.loss = *loss;
  options.loss_scale = o.loss_scale;
  options.position_noise = o.position_noise_um * 1e-6;
  options.angle_noise = o.angle_noise_deg * std::numbers::pi / 180.0;
  options.track_model.response_lag = o.response_lag_ms * 1e-3;
  options.track_model.sway = o.sway;
  options.track_model.sway_angular_velocity = o.sway_omega;
  options.track_model.sway_amplitude = o.sway_amplitude;
  options.max_evaluations = o.max_evaluations;
  options.threads = o.threads;
  if (const std::string e = options.ValidationError(); !e.empty()) {
    throw UsageError("bad option: " + e + " (see --help for the flags)");
  }
  if (o.tracks.empty()) throw UsageError("give at least one track file");
  model::CellParameters initial;
  if (!o.cell.empty()) initial = LoadScenario(o.cell).cell;
  StagedDirectory out(o.out);  // checked before any work

  std::vector<calibration::Track> tracks;
  try {
    for (const std::string& path : o.tracks)
      tracks.push_back(calibration::ReadTrackFile(path));
  } catch (const calibration::TrackError& e) {
    throw UsageError(e.what());
  }

  const calibration::CalibrationSummary s = calibration::Calibrate(tracks, initial, options);
  std::cout << s.FullReport();

  json parameters = json::object();
  for (const auto& f : s.parameters) {
    parameters[f.name] = {
        {"value", Displayed(f.name, f.value)},
        {"std_error",
         std::isfinite(f.std_error) ? json(Displayed(f.name, f.std_error)) : json(nullptr)},
        {"initial", Displayed(f.name, f.initial)}};
  }
  json correlation = json::array();
  for (Eigen::Index a = 0; a < s.correlation.rows(); ++a) {
    json row = json::array();
    for (Eigen::Index b = 0; b < s.correlation.cols(); ++b) {
      const double r = s.correlation(a, b);
      row.push_back(std::isfinite(r) ? json(r) : json(nullptr));
    }
    correlation.push_back(row);
  }
  json rms = json::object(), poses = json::object();
  for (const auto& t : s.tracks) {
    rms[t.name] = t.rms_position_residual * 1e6;
    poses[t.name] = {{"x_um", t.pose.x0 * 1e6},
                     {"y_um", t.pose.y0 * 1e6},
                     {"heading_deg", t.pose.heading0 * 180.0 / std::numbers::pi}};
    if (s.track_model.sway) {
      poses[t.name]["sway_phase_deg"] = t.pose.sway_phase * 180.0 / std::numbers::pi;
    }
  }
  json names = json::array();
  for (const auto& f : s.parameters)
    names.push_back(f.name);
  const json summary = {{"parameters", parameters},       {"correlation", correlation},
                        {"correlation_order", names},     {"rms_residual_um", rms},
                        {"initial_poses", poses},         {"evaluations", s.evaluations},
                        {"algorithm", s.algorithm},       {"status", s.status},
                        {"converged", s.IsConverged()},   {"message", s.message},
                        {"initial_cost", s.initial_cost}, {"final_cost", s.final_cost},
                        {"solve_time_s", s.solve_time},   {"warnings", s.warnings}};
  const std::string summary_path = out.Stage("summary.json");
  const std::string cell_path = out.Stage("cell.yaml");
  const std::string fit_path = out.Scratch("fit.csv");
  {
    std::ofstream j(summary_path);
    j << summary.dump(2) << "\n";
    std::ofstream y(cell_path);
    y << CellYaml(s.cell, s.track_model);
    // The measured and fitted paths for the plot.
    std::ofstream f(fit_path);
    f << "track,t_s,X_um,Y_um,fit_X_um,fit_Y_um\n";
    for (std::size_t k = 0; k < tracks.size(); ++k) {
      const auto& t = tracks[k];
      const auto& r = s.tracks[k];
      const auto sim = calibration::SimulateTrack(t, s.cell, r.pose, s.track_model);
      const std::size_t stride = std::max<std::size_t>(1, t.size() / 2000);
      for (std::size_t i = 0; i < t.size(); i += stride) {
        f << k << "," << t.time[i] << "," << t.position[i].x() * 1e6 << ","
          << t.position[i].y() * 1e6 << "," << sim.position[i].x() * 1e6 << ","
          << sim.position[i].y() * 1e6 << "\n";
      }
    }
    if (!j || !y || !f) throw std::runtime_error("cannot write the outputs in " + o.out);
  }
  if (!o.no_plot) {
    RunPlotScript("plot_fit.py", {"--fit", fit_path, "--out", out.Stage("fit.png")});
  }
  out.Commit();
  std::cout << "outputs: " << o.out << "/cell.yaml, summary.json" << (o.no_plot ? "" : ", fit.png")
            << "\n";
  return s.IsConverged() ? kExitSuccess : kExitJobFailed;
}

}  // namespace

Command AddCalibrateCommand(CLI::App& parent) {
  auto o = std::make_shared<CalibrateFlags>();
  CLI::App* app = parent.add_subcommand(
      "calibrate",
      "Fits the cell's parameters to tracked trajectories (track files: "
      "t_s,X_um,Y_um[,phi_deg],Ex_V_per_cm,Ey_V_per_cm) with NLopt. Writes DIR/cell.yaml, "
      "summary.json and fit.png.");
  app->add_option("tracks", o->tracks, "track files (CSV)")->required();
  app->add_option("--fit", o->fit,
                  "parameters to fit, comma-separated: beta_m_per_V, f0n_N_per_m, delta, "
                  "length_um, width_um, boundary_offset_um, response_lag_ms, sway_omega_rad_per_s, "
                  "sway_amplitude")
      ->capture_default_str();
  app->add_option("--cell", o->cell, "scenario whose cell: block is the initial cell (Table 1)");
  app->add_option("--algorithm", o->algorithm, "lbfgs, slsqp, mma (gradient) or bobyqa")
      ->capture_default_str();
  app->add_option("--loss", o->loss, "squared, huber or soft-l1")->capture_default_str();
  app->add_option("--loss-scale", o->loss_scale, "the robust loss's scale, in noise sigmas")
      ->capture_default_str();
  app->add_option("--position-noise-um", o->position_noise_um, "tracker position noise [um]")
      ->capture_default_str();
  app->add_option("--angle-noise-deg", o->angle_noise_deg, "tracker angle noise [deg]")
      ->capture_default_str();
  app->add_option("--response-lag-ms", o->response_lag_ms,
                  "the field's response lag [ms]: fixed, or the initial value when fitted")
      ->capture_default_str();
  app->add_flag("--sway", o->sway,
                "model the spiral sway of Sec. 3.5 (each track gets a phase); needed to fit "
                "sway_omega_rad_per_s or sway_amplitude");
  app->add_option("--sway-omega-rad-per-s", o->sway_omega, "the sway's omega: fixed or initial")
      ->capture_default_str();
  app->add_option("--sway-amplitude", o->sway_amplitude, "the sway's V_Ybar / V_Xbar")
      ->capture_default_str();
  app->add_option("--max-evaluations", o->max_evaluations, "NLopt's evaluation limit")
      ->capture_default_str();
  app->add_option("--threads", o->threads, "tracks simulated in parallel (0: all cores)")
      ->capture_default_str();
  app->add_option("--out", o->out, "output directory")->required();
  app->add_flag("--no-plot", o->no_plot, "do not draw fit.png");
  return {app, [o] { return RunCalibrate(*o); }};
}

}  // namespace galvaplan::cli
