#include "cell_options.hpp"

#include <cmath>
#include <sstream>

#include "cli_common.hpp"
#include "galvaplan/model/units.hpp"

namespace galvaplan::cli {

void RequireFinite(const char* flag, double value) {
  if (!std::isfinite(value)) {
    std::ostringstream os;
    os << flag << " must be a finite number, got " << value;
    throw UsageError(os.str());
  }
}

void CheckFieldMagnitude(const char* flag, double v_per_cm, bool allow_lethal) {
  constexpr double kLethal = 6.0, kAbsurd = 1000.0;
  std::ostringstream os;
  os << flag << " " << v_per_cm;
  if (v_per_cm > kAbsurd) {
    throw UsageError(os.str() + " V/cm is absurd: expected at most 6 V/cm (cells die above it)");
  }
  if (v_per_cm > kLethal && !allow_lethal) {
    throw UsageError(os.str() +
                     " V/cm is above 6 V/cm, where cells die (Sec. 3.6); pass "
                     "--allow-lethal-field to compute it anyway");
  }
}

void CellOptions::AddTo(CLI::App& app) {
  app.add_option("--length-um", length_um, "cell length 2L [um] (Table 1: 100)")
      ->capture_default_str();
  app.add_option("--width-um", width_um, "cell width 2R [um] (Table 1: 25)")->capture_default_str();
  app.add_option("--boundary-offset-um", boundary_offset_um,
                 "offset l of the ciliary boundary plane [um] (Table 1: 10)")
      ->capture_default_str();
}

model::CellParameters CellOptions::ToParameters() const {
  RequireFinite("--length-um", length_um);
  RequireFinite("--width-um", width_um);
  RequireFinite("--boundary-offset-um", boundary_offset_um);
  model::CellParameters p = model::CellParameters::TableOne();
  p.half_length = model::units::FromMicrometres(0.5 * length_um);
  p.half_width = model::units::FromMicrometres(0.5 * width_um);
  p.boundary_offset = model::units::FromMicrometres(boundary_offset_um);
  if (!(length_um > 0.0)) throw UsageError("--length-um must be positive");
  if (!(width_um > 0.0)) throw UsageError("--width-um must be positive");
  if (!(boundary_offset_um > 0.0)) throw UsageError("--boundary-offset-um must be positive");
  if (!(boundary_offset_um < 0.5 * width_um)) {
    throw UsageError(
        "--boundary-offset-um (l) must be smaller than half of --width-um (R): the "
        "model needs 0 < l < R < L");
  }
  if (!(width_um < length_um)) {
    throw UsageError("--width-um must be smaller than --length-um: the model needs R < L");
  }
  p.Validate();
  return p;
}

}  // namespace galvaplan::cli
