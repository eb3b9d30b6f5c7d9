// galvaplan profile --field-V-per-cm E --out FILE: torque, propulsion and potential against the
// relative angle over [−180°, 180°] (Figs. 5 and 6 of the paper).
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>

#include "atomic_file.hpp"
#include "cell_options.hpp"
#include "cli_common.hpp"
#include "commands.hpp"
#include "galvaplan/model/analysis.hpp"
#include "galvaplan/model/units.hpp"

namespace galvaplan::cli {
namespace {

struct ProfileOptions {
  double field_v_per_cm = 0.0;
  std::string out;
  double step_deg = 1.0;
  bool allow_lethal_field = false;
  CellOptions cell;
};

int RunProfile(const ProfileOptions& o) {
  RequireFinite("--field-V-per-cm", o.field_v_per_cm);
  RequireFinite("--step-deg", o.step_deg);
  if (o.field_v_per_cm < 0.0) {
    throw UsageError("--field-V-per-cm must be >= 0 (the field magnitude), got " +
                     std::to_string(o.field_v_per_cm));
  }
  CheckFieldMagnitude("--field-V-per-cm", o.field_v_per_cm, o.allow_lethal_field);
  if (!(o.step_deg > 0.0 && o.step_deg <= 90.0)) {
    throw UsageError("--step-deg must be in (0, 90], got " + std::to_string(o.step_deg));
  }
  const double intervals = 360.0 / o.step_deg;
  if (std::abs(intervals - std::round(intervals)) > 1e-9 * intervals) {
    throw UsageError("--step-deg must divide 360 evenly, got " + std::to_string(o.step_deg));
  }
  const model::CellParameters params = o.cell.ToParameters();
  const double field = model::units::FromVoltsPerCentimetre(o.field_v_per_cm);
  const auto samples =
      model::ForceProfile(params, field, static_cast<int>(std::round(intervals)) + 1);

  AtomicFile file(o.out);
  std::ostream& out = file.stream();
  out << "phi_deg,torque_Nm,propulsion_N,potential_J\n";
  char line[160];
  for (const auto& s : samples) {
    std::snprintf(line, sizeof line, "%.10g,%.10g,%.10g,%.10g\n",
                  model::units::ToDegrees(s.relative_angle), s.torque + 0.0, s.propulsion,
                  s.potential + 0.0);
    out << line;
  }
  file.Commit();
  std::cout << "wrote " << samples.size() << " rows to " << o.out << "\n";
  return kExitSuccess;
}

}  // namespace

Command AddProfileCommand(CLI::App& parent) {
  auto options = std::make_shared<ProfileOptions>();
  CLI::App* app = parent.add_subcommand(
      "profile",
      "Torque, propulsion and potential against the relative angle phi over [-180, 180] deg "
      "(Figs. 5, 6). CSV columns: phi_deg,torque_Nm,propulsion_N,potential_J.");
  app->add_option("--field-V-per-cm", options->field_v_per_cm, "field magnitude |E| [V/cm]")
      ->required();
  app->add_option("--out", options->out, "output CSV file")->required();
  app->add_option("--step-deg", options->step_deg, "angle step [deg]; must divide 360")
      ->capture_default_str();
  app->add_flag("--allow-lethal-field", options->allow_lethal_field,
                "allow fields above 6 V/cm (lethal to cells)");
  options->cell.AddTo(*app);
  return {app, [options] { return RunProfile(*options); }};
}

}  // namespace galvaplan::cli
