// galvaplan uturn --field-V-per-cm E --from-deg A --to-deg B: the U-turn time of Sec. 3.6.
#include <cmath>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "cell_options.hpp"
#include "cli_common.hpp"
#include "commands.hpp"
#include "galvaplan/model/experiments.hpp"
#include "galvaplan/model/units.hpp"

namespace galvaplan::cli {
namespace {

struct UTurnFlags {
  double field_v_per_cm = 0.0;
  double from_deg = 0.0;
  double to_deg = 0.0;
  double max_time_s = 60.0;
  bool allow_lethal_field = false;
  CellOptions cell;
};

int RunUTurn(const UTurnFlags& o) {
  RequireFinite("--field-V-per-cm", o.field_v_per_cm);
  RequireFinite("--from-deg", o.from_deg);
  RequireFinite("--to-deg", o.to_deg);
  RequireFinite("--max-time-s", o.max_time_s);
  if (!(o.field_v_per_cm > 0.0)) {
    throw UsageError("--field-V-per-cm must be > 0 (the torque is defined only for E != 0)");
  }
  CheckFieldMagnitude("--field-V-per-cm", o.field_v_per_cm, o.allow_lethal_field);
  if (std::abs(o.from_deg) > 360.0 || std::abs(o.to_deg) > 360.0) {
    throw UsageError("--from-deg and --to-deg must be within [-360, 360] degrees");
  }
  if (!(o.max_time_s > 0.0 && o.max_time_s <= 3600.0)) {
    throw UsageError("--max-time-s must be in (0, 3600]");
  }
  model::UTurnOptions options;
  options.max_time = o.max_time_s;
  const auto t = model::UTurnTime(
      o.cell.ToParameters(), model::units::FromVoltsPerCentimetre(o.field_v_per_cm),
      model::units::FromDegrees(o.from_deg), model::units::FromDegrees(o.to_deg), options);
  if (!t) {
    std::cerr << "galvaplan uturn: the heading did not reach " << o.to_deg << " deg within "
              << o.max_time_s << " s (at +-180 deg the torque is zero, Sec. 3.2; "
              << "a heading on the far side of 0 is never reached)\n";
    return kExitJobFailed;
  }
  std::cout << nlohmann::json{{"uturn_time_s", *t}}.dump() << "\n";
  return kExitSuccess;
}

}  // namespace

Command AddUTurnCommand(CLI::App& parent) {
  auto o = std::make_shared<UTurnFlags>();
  CLI::App* app = parent.add_subcommand(
      "uturn",
      "U-turn time (Sec. 3.6): a cell at rest with heading --from-deg, a constant field along +X "
      "from t = 0; the time (full model) until its heading first reaches --to-deg. Prints JSON "
      "{\"uturn_time_s\": ...}.");
  app->add_option("--field-V-per-cm", o->field_v_per_cm, "field magnitude [V/cm]")->required();
  app->add_option("--from-deg", o->from_deg, "initial heading relative to the field [deg]")
      ->required();
  app->add_option("--to-deg", o->to_deg, "heading that ends the U-turn [deg]")->required();
  app->add_option("--max-time-s", o->max_time_s, "give up after this long [s]")
      ->capture_default_str();
  app->add_flag("--allow-lethal-field", o->allow_lethal_field,
                "allow fields above 6 V/cm (lethal to cells)");
  o->cell.AddTo(*app);
  return {app, [o] { return RunUTurn(*o); }};
}

}  // namespace galvaplan::cli
