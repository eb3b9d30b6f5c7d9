// Command-line flags for the cell's shape (µm at the edge, SI inside), shared by subcommands.
#pragma once

#include <CLI/CLI.hpp>

#include "galvaplan/model/cell_parameters.hpp"

namespace galvaplan::cli {

struct CellOptions {
  double length_um = 100.0;          ///< 2L
  double width_um = 25.0;            ///< 2R
  double boundary_offset_um = 10.0;  ///< l

  /// Adds --length-um, --width-um and --boundary-offset-um to `app`.
  void AddTo(CLI::App& app);
  /// Table 1 with the flags' shape; throws UsageError naming the flag when invalid.
  [[nodiscard]] model::CellParameters ToParameters() const;
};

/// Throws UsageError "<flag> must be a finite number, got <value>" for NaN/inf.
void RequireFinite(const char* flag, double value);

/// Field magnitudes: above 6 V/cm (lethal, Sec. 3.6) only with `allow_lethal`; above
/// 1000 V/cm never. Throws UsageError naming `flag`.
void CheckFieldMagnitude(const char* flag, double v_per_cm, bool allow_lethal);

}  // namespace galvaplan::cli
