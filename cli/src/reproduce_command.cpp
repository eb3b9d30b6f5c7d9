// galvaplan reproduce --figure N --out DIR: the paper's numerical experiments (Figs. 5–10, 12)
// as DIR/figN.csv and DIR/figN.png. Set-ups follow Secs. 3.2–3.8; docs/simulation.md says
// where the paper was ambiguous and what we chose.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <numbers>
#include <sstream>

#include "cli_common.hpp"
#include "commands.hpp"
#include "galvaplan/model/analysis.hpp"
#include "galvaplan/model/experiments.hpp"
#include "galvaplan/model/monte_carlo.hpp"
#include "galvaplan/model/units.hpp"
#include "plotting.hpp"
#include "progress_bar.hpp"
#include "staged_directory.hpp"
#include "validators.hpp"

namespace galvaplan::cli {
namespace {

using namespace galvaplan::model;
using units::FromDegrees;
using units::FromVoltsPerCentimetre;
using units::ToDegrees;
using units::ToMicrometres;

std::string Row(std::initializer_list<double> values) {
  std::string line;
  char cell[40];
  for (double v : values) {
    std::snprintf(cell, sizeof cell, "%.10g", v + 0.0);
    line += (line.empty() ? "" : ",") + std::string(cell);
  }
  return line + "\n";
}

// Figs. 5 and 6: the torque and the potential against φ at 5 V/cm.
std::string ProfileFigure() {
  std::string csv = "phi_deg,torque_Nm,propulsion_N,potential_J\n";
  for (const ProfileSample& s : ForceProfile(CellParameters{}, FromVoltsPerCentimetre(5.0), 361)) {
    csv += Row({ToDegrees(s.relative_angle), s.torque, s.propulsion, s.potential});
  }
  return csv;
}

// Fig. 7: eleven cells from the origin, initial angles −150°, −120°, …, 150°, 5 V/cm along +X.
std::string Figure7() {
  std::string csv = "initial_angle_deg,t_s,X_um,Y_um,phi_deg\n";
  const ExponentialIntegrator sim{FullDynamics(CellParameters{})};
  SimulationOptions so;
  so.duration = 4.0;
  so.output_interval = 0.01;
  const FieldSchedule field = FieldSchedule::Constant(FieldVector(FromVoltsPerCentimetre(5.0), 0));
  for (int a = -150; a <= 150; a += 30) {
    const auto r = sim.Simulate(FullDynamics::AtRest(0, 0, FromDegrees(a)), field, so);
    for (std::size_t i = 0; i < r.times.size(); ++i) {
      const auto& q = r.states[i];
      csv +=
          Row({double(a), r.times[i], ToMicrometres(q[0]), ToMicrometres(q[1]), ToDegrees(q[4])});
    }
  }
  return csv;
}

// Fig. 8: ten trials from 180° with the spiral and brown noise of Sec. 3.5, 5 V/cm.
std::string Figure8(std::uint64_t seed, double noise_magnitude) {
  std::string csv = "trial,t_s,X_um,Y_um,phi_deg\n";
  SimulationOptions so;
  so.duration = 8.0;
  so.output_interval = 0.01;
  MonteCarloOptions mc;
  mc.cells = 10;
  mc.seed = seed;
  mc.sway_parameters.noise_magnitude = noise_magnitude;
  ProgressBar bar;
  mc.progress = [&bar](int done, int total) { bar.Update(done, total); };
  const auto cells =
      RunMonteCarlo(CellParameters{}, FullDynamics::AtRest(0, 0, std::numbers::pi),
                    FieldSchedule::Constant(FieldVector(FromVoltsPerCentimetre(5.0), 0)), so, mc);
  for (std::size_t k = 0; k < cells.size(); ++k) {
    const auto& r = cells[k].result;
    for (std::size_t i = 0; i < r.times.size(); ++i) {
      const auto& q = r.states[i];
      csv += Row(
          {double(k + 1), r.times[i], ToMicrometres(q[0]), ToMicrometres(q[1]), ToDegrees(q[4])});
    }
  }
  return csv;
}

double UTurnOrThrow(const CellParameters& p, double field_v_per_cm, double from_deg) {
  const auto t = UTurnTime(p, FromVoltsPerCentimetre(field_v_per_cm), FromDegrees(from_deg),
                           FromDegrees(15.0));
  if (!t) throw std::runtime_error("a U-turn of the sweep did not complete");
  return *t;
}

// Fig. 9a: U-turn time (165° → 15°) against the field magnitude.
std::string Figure9a() {
  std::string csv = "field_V_per_cm,uturn_time_s\n";
  for (int i = 1; i <= 24; ++i) {
    const double e = 0.25 * i;
    csv += Row({e, UTurnOrThrow(CellParameters{}, e, 165.0)});
  }
  return csv;
}

// Fig. 9b: U-turn time (→ 15°) at 5 V/cm against the initial angle.
std::string Figure9b() {
  std::string csv = "initial_angle_deg,uturn_time_s\n";
  for (int a = 20; a <= 175; a += 5)
    csv += Row({double(a), UTurnOrThrow(CellParameters{}, 5.0, a)});
  return csv;
}

// Fig. 10a: against L with R = 12.5 µm; Fig. 10b: against R with L = 50 µm (5 V/cm, 165°).
std::string Figure10(bool vary_length) {
  std::string csv = vary_length ? "half_length_um,uturn_time_s\n" : "half_width_um,uturn_time_s\n";
  const double lo = vary_length ? 15.0 : 11.0, hi = vary_length ? 100.0 : 45.0;
  for (double v = lo; v <= hi + 1e-9; v += vary_length ? 2.5 : 1.0) {
    CellParameters p;
    (vary_length ? p.half_length : p.half_width) = v * 1e-6;
    csv += Row({v, UTurnOrThrow(p, 5.0, 165.0)});
  }
  return csv;
}

// Fig. 12: X(t) for 3 s after the field reverses, 4.1 V/cm. The paper's initial angle 33.6457°
// (the mean of its trials) is read as measured from the anode, i.e. from the direction the cell
// swam before the reversal: heading 180° − 33.6457° relative to the new field. The six trials'
// own initial angles are simulated too (the paper overlays their measured X(t), which we lack).
std::string Figure12() {
  std::string csv = "initial_angle_deg,t_s,X_um\n";
  const ExponentialIntegrator sim{FullDynamics(CellParameters{})};
  SimulationOptions so;
  so.duration = 3.0;
  so.output_interval = 0.01;
  const FieldSchedule field = FieldSchedule::Constant(FieldVector(FromVoltsPerCentimetre(4.1), 0));
  for (double a : {33.6457, 58.9055, 20.8729, 22.6034, 36.1584, 29.3349, 33.9990}) {
    const auto r = sim.Simulate(FullDynamics::AtRest(0, 0, FromDegrees(180.0 - a)), field, so);
    for (std::size_t i = 0; i < r.times.size(); ++i) {
      csv += Row({a, r.times[i], ToMicrometres(r.states[i][0])});
    }
  }
  return csv;
}

struct ReproduceFlags {
  std::string figure;
  std::string out;
  std::uint64_t seed = 2006;
  double noise_magnitude = SwayParameters{}.noise_magnitude;
};

int RunReproduce(const ReproduceFlags& o) {
  static const std::map<std::string, std::string> kKnown = {
      {"5", "torque"}, {"6", "potential"}, {"7", "uturns"},  {"8", "noisy"},    {"9a", "field"},
      {"9b", "angle"}, {"10a", "length"},  {"10b", "width"}, {"12", "reversal"}};
  if (!kKnown.count(o.figure)) {
    throw UsageError("--figure '" + o.figure + "' is not one of 5, 6, 7, 8, 9a, 9b, 10a, 10b, 12");
  }
  if (!std::isfinite(o.noise_magnitude) || o.noise_magnitude < 0.0 || o.noise_magnitude > 1.0) {
    throw UsageError("--noise-magnitude must be in [0, 1]");
  }
  std::string csv;
  if (o.figure == "5" || o.figure == "6")
    csv = ProfileFigure();
  else if (o.figure == "7")
    csv = Figure7();
  else if (o.figure == "8")
    csv = Figure8(o.seed, o.noise_magnitude);
  else if (o.figure == "9a")
    csv = Figure9a();
  else if (o.figure == "9b")
    csv = Figure9b();
  else if (o.figure == "10a")
    csv = Figure10(true);
  else if (o.figure == "10b")
    csv = Figure10(false);
  else
    csv = Figure12();

  StagedDirectory dir(o.out);
  const std::string name = "fig" + o.figure;
  const std::string csv_temp = dir.Stage(name + ".csv");
  const std::string png_temp = dir.Stage(name + ".png");
  {
    std::ofstream f(csv_temp);
    f << csv;
    if (!f) throw std::runtime_error("cannot write " + dir.Target(name + ".csv"));
  }
  RunPlotScript("plot_figure.py", {"--figure", o.figure, "--csv", csv_temp, "--out", png_temp});
  dir.Commit();
  std::cout << "wrote " << dir.Target(name + ".csv") << " and " << dir.Target(name + ".png")
            << "\n";
  return kExitSuccess;
}

}  // namespace

Command AddReproduceCommand(CLI::App& parent) {
  auto o = std::make_shared<ReproduceFlags>();
  CLI::App* app = parent.add_subcommand(
      "reproduce",
      "The paper's numerical experiments: --figure 5 (torque), 6 (potential), 7 (U-turns), 8 "
      "(noisy U-turns), 9a/9b (U-turn time vs field, angle), 10a/10b (vs L, R), 12 (X(t) after a "
      "field reversal). Writes DIR/figN.csv and DIR/figN.png.");
  app->add_option("--figure", o->figure, "figure: 5, 6, 7, 8, 9a, 9b, 10a, 10b or 12")->required();
  app->add_option("--out", o->out, "output directory (created if missing)")->required();
  app->add_option("--seed", o->seed, "seed of the noisy trials (figure 8)")
      ->check(SeedValidator())
      ->capture_default_str();
  app->add_option("--noise-magnitude", o->noise_magnitude,
                  "brown-noise magnitude sigma [1/sqrt(s)] of figure 8 (paper: 8e-9)")
      ->capture_default_str();
  return {app, [o] { return RunReproduce(*o); }};
}

}  // namespace galvaplan::cli
