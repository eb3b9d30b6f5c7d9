// Track files: what a tracker recorded of one cell, and the field applied at each sample.
//
// CSV with a header naming the columns, in this order:
//   t_s,X_um,Y_um,phi_deg,Ex_V_per_cm,Ey_V_per_cm      (phi_deg: the body angle as measured)
//   t_s,X_um,Y_um,Ex_V_per_cm,Ey_V_per_cm              (no angle measured)
// Times strictly increasing; every value finite; at least two rows; the field (V/cm) is the one
// applied from that sample to the next (held), |components| ≤ 1e4 V/cm; positions within 1 m.
// Errors name the file and line, like schedule files (model/field_schedule.hpp).
#pragma once

#include <Eigen/Core>
#include <stdexcept>
#include <string>
#include <vector>

#include "galvaplan/model/dynamics.hpp"

namespace galvaplan::calibration {

class TrackError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Track {
  std::string name;                       ///< where it came from (the file), for reports
  std::vector<double> time;               ///< t_i [s], increasing
  std::vector<Eigen::Vector2d> position;  ///< centre [m]
  std::vector<double> body_angle;         ///< [rad] (empty when not measured)
  std::vector<model::FieldVector> field;  ///< applied on [t_i, t_{i+1}) [V/m]

  [[nodiscard]] std::size_t size() const { return time.size(); }
  [[nodiscard]] bool has_angle() const { return !body_angle.empty(); }
  /// Throws TrackError naming `name` when the columns disagree in length or break the rules.
  void Validate() const;
};

/// Parses CSV text; `source` names it in errors.
Track ParseTrackCsv(const std::string& text, const std::string& source);
/// Reads a track file (at most 64 MiB).
Track ReadTrackFile(const std::string& path);
/// Writes `track` as CSV (with phi_deg when it has angles), 15 significant digits.
std::string TrackToCsv(const Track& track);

}  // namespace galvaplan::calibration
