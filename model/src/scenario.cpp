#include "galvaplan/model/scenario.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "galvaplan/model/units.hpp"

namespace galvaplan::model {
namespace {

// Bounds beyond which a number is a mistake (usually of units), not a scenario.
constexpr double kMaxCoordinate = 1.0;   // m: 1e6 µm
constexpr double kMaxCellSize = 1.0e-2;  // m: 1 cm
constexpr double kAbsurdField = 1.0e5;   // V/m: 1000 V/cm
constexpr double kLethalField = 600.0;   // V/m: 6 V/cm (Sec. 3.6)
constexpr double kMaxRate = 1.0e8;       // V/m/s: 1e6 V/cm/s
constexpr double kMaxDuration = 1.0e5;   // s

std::string Num(double v) {
  std::ostringstream os;
  os.precision(8);
  os << v;
  return os.str();
}

class Checker {
 public:
  std::vector<Scenario::Problem> problems;

  void Add(std::string key, std::string message) {
    problems.push_back({std::move(key), std::move(message)});
  }
  // A finite number in (lo, hi] (or [lo, hi] with `allow_lo`), reported in `unit_scale` units.
  bool Range(const std::string& key, double si, double scale, double lo, double hi, bool allow_lo,
             const char* what) {
    const double v = si / scale;
    if (!std::isfinite(si)) {
      Add(key, std::string("expected a finite number (") + what + "), got " + Num(v));
      return false;
    }
    if (allow_lo ? si < lo : si <= lo) {
      Add(key, std::string("expected ") + what + (allow_lo ? " >= " : " > ") + Num(lo / scale) +
                   ", got " + Num(v));
      return false;
    }
    if (si > hi) {
      Add(key, std::string("expected ") + what + " <= " + Num(hi / scale) + ", got " + Num(v) +
                   " (check the units)");
      return false;
    }
    return true;
  }
  bool Coordinate(const std::string& key, double si) {
    return Range(key, si, units::kMetresPerMicrometre, -kMaxCoordinate, kMaxCoordinate, true,
                 "a coordinate in um");
  }
  bool Angle(const std::string& key, double rad) {
    return Range(key, rad, units::kRadiansPerDegree, -2 * std::numbers::pi, 2 * std::numbers::pi,
                 true, "an angle in degrees within [-360, 360]");
  }
};

}  // namespace

const char* ObjectiveName(Objective objective) {
  return objective == Objective::kMinTime ? "min_time" : "min_energy";
}

std::vector<Scenario::Problem> Scenario::Problems() const {
  Checker c;
  constexpr double um = units::kMetresPerMicrometre;
  constexpr double v_per_cm = units::kVoltsPerMetrePerVoltPerCentimetre;

  // Cell (in the file: full length and width).
  const bool length_ok =
      c.Range("cell.length_um", 2 * cell.half_length, um, 0, kMaxCellSize, false, "a length in um");
  const bool width_ok =
      c.Range("cell.width_um", 2 * cell.half_width, um, 0, kMaxCellSize, false, "a width in um");
  const bool offset_ok = c.Range("cell.boundary_offset_um", cell.boundary_offset, um, 0,
                                 kMaxCellSize, false, "an offset in um");
  // Compared with a relative margin: 12.5 µm against 25 µm / 2 is equal in the file's terms even
  // when the conversions to metres round differently.
  if (offset_ok && width_ok && !(cell.boundary_offset < cell.half_width * (1 - 1e-12))) {
    c.Add("cell.boundary_offset_um",
          "the boundary offset l = " + Num(cell.boundary_offset / um) +
              " um must be smaller than half the width (R = " + Num(cell.half_width / um) +
              " um): the model needs 0 < l < R < L");
  }
  if (width_ok && length_ok && !(cell.half_width < cell.half_length * (1 - 1e-12))) {
    c.Add("cell.width_um",
          "the width " + Num(2 * cell.half_width / um) + " um must be smaller than the length " +
              Num(2 * cell.half_length / um) + " um (the cell is an ellipse R < L)");
  }
  c.Range("cell.viscosity_Pa_s", cell.viscosity, 1.0, 0, 1e3, false, "a viscosity in Pa*s");
  c.Range("cell.density_kg_per_m3", cell.density, 1.0, 0, 1e5, false, "a density in kg/m^3");
  c.Range("cell.beta_m_per_V", cell.beta, 1.0, 0, 1.0, true, "beta in m/V");
  c.Range("cell.f0n_N_per_m", cell.f0n, 1.0, 0, 1.0, false, "a force per length in N/m");
  c.Range("cell.delta", cell.delta, 1.0, 0, 1e6, false, "a positive coefficient");

  // Start.
  c.Coordinate("start.x_um", start.x);
  c.Coordinate("start.y_um", start.y);
  c.Angle("start.heading_deg", start.heading);

  // Field.
  const bool max_ok = c.Range("field.max_V_per_cm", field.max_magnitude, v_per_cm, 0, kAbsurdField,
                              false, "a field magnitude in V/cm");
  const bool min_ok = c.Range("field.min_V_per_cm", field.min_magnitude, v_per_cm, 0, kAbsurdField,
                              false, "a field magnitude in V/cm");
  if (max_ok && min_ok && field.min_magnitude > field.max_magnitude) {
    c.Add("field.min_V_per_cm",
          "E_min = " + Num(field.min_magnitude / v_per_cm) +
              " V/cm is above E_max = " + Num(field.max_magnitude / v_per_cm) + " V/cm");
  }
  if (max_ok && field.max_magnitude > kLethalField && !field.allow_lethal_field) {
    c.Add("field.max_V_per_cm", "E_max = " + Num(field.max_magnitude / v_per_cm) +
                                    " V/cm is above 6 V/cm, where cells die (Sec. 3.6); set "
                                    "field.allow_lethal_field: true to allow it");
  }
  if (field.max_rate) {
    c.Range("field.max_rate_V_per_cm_per_s", *field.max_rate, v_per_cm, 0, kMaxRate, false,
            "a rate in V/cm/s (or 'unlimited')");
  }
  if (start_field) {
    const double m = start_field->norm();
    if (!start_field->allFinite()) {
      c.Add("start.field_V_per_cm", "expected two finite numbers [Ex, Ey] in V/cm");
    } else if (max_ok && min_ok &&
               (m < field.min_magnitude * (1 - 1e-9) || m > field.max_magnitude * (1 + 1e-9))) {
      c.Add("start.field_V_per_cm",
            "|E| = " + Num(m / v_per_cm) + " V/cm must lie within [field.min_V_per_cm, " +
                "field.max_V_per_cm] = [" + Num(field.min_magnitude / v_per_cm) + ", " +
                Num(field.max_magnitude / v_per_cm) +
                "] V/cm (the field of a running schedule is on and within its bounds)");
    }
  }

  if (planned_sway) {
    try {
      planned_sway->Validate();
      if (!planned_sway->spiral) throw std::invalid_argument("spiral is off: leave it empty");
    } catch (const std::invalid_argument& e) {
      c.Add("planned_sway", e.what());
    }
  }

  if (!(turn_rate_fraction > 0.0 && turn_rate_fraction <= 1.0)) {
    c.Add("turn_rate_fraction",
          "expected a share of the peak turn rate in (0, 1], got " + Num(turn_rate_fraction));
  }

  if (!(std::isfinite(planned_response_lag) && planned_response_lag >= 0.0 &&
        planned_response_lag <= 100.0)) {
    c.Add("planned_response_lag", "expected a lag in [0, 100] s, got " + Num(planned_response_lag));
  }
  if (start_acting_field &&
      (!start_acting_field->allFinite() ||
       (max_ok && start_acting_field->norm() > field.max_magnitude * (1 + 1e-9)))) {
    c.Add("start_acting_field", "expected two finite numbers with |E| <= field.max_V_per_cm");
  }

  // Chamber.
  if (chamber) {
    bool ok = c.Coordinate("chamber.x_min_um", chamber->x_min);
    ok = c.Coordinate("chamber.x_max_um", chamber->x_max) && ok;
    ok = c.Coordinate("chamber.y_min_um", chamber->y_min) && ok;
    ok = c.Coordinate("chamber.y_max_um", chamber->y_max) && ok;
    if (ok && !(chamber->x_min < chamber->x_max)) {
      c.Add("chamber.x_max_um", "x_max_um must be greater than x_min_um");
    }
    if (ok && !(chamber->y_min < chamber->y_max)) {
      c.Add("chamber.y_max_um", "y_max_um must be greater than y_min_um");
    }
  }

  // Obstacles.
  for (std::size_t i = 0; i < obstacles.size(); ++i) {
    const std::string key = "obstacles[" + std::to_string(i) + "]";
    c.Coordinate(key + ".x_um", obstacles[i].centre.x());
    c.Coordinate(key + ".y_um", obstacles[i].centre.y());
    c.Range(key + ".radius_um", obstacles[i].radius, um, 0, kMaxCoordinate, false,
            "a radius in um");
  }
  auto inside_obstacle = [&](const Eigen::Vector2d& p) -> int {
    for (std::size_t i = 0; i < obstacles.size(); ++i) {
      if ((p - obstacles[i].centre).norm() < obstacles[i].radius) return static_cast<int>(i);
    }
    return -1;
  };
  const bool start_finite = std::isfinite(start.x) && std::isfinite(start.y);
  const Eigen::Vector2d start_point(start.x, start.y);
  if (start_finite && chamber && !chamber->Contains(start_point)) {
    c.Add("start", "the start (" + Num(start.x / um) + ", " + Num(start.y / um) +
                       ") um is outside the chamber");
  }
  if (start_finite) {
    if (const int k = inside_obstacle(start_point); k >= 0) {
      c.Add("start", "the start is inside obstacles[" + std::to_string(k) + "]");
    }
  }

  // Waypoints.
  if (waypoints.empty()) c.Add("waypoints", "expected at least one waypoint");
  for (std::size_t i = 0; i < waypoints.size(); ++i) {
    const Waypoint& w = waypoints[i];
    const std::string key = "waypoints[" + std::to_string(i) + "]";
    const bool x_ok = c.Coordinate(key + ".x_um", w.position.x());
    const bool y_ok = c.Coordinate(key + ".y_um", w.position.y());
    c.Range(key + ".radius_um", w.radius, um, 0, kMaxCoordinate, false, "a radius in um");
    if (w.heading) c.Angle(key + ".heading_deg", *w.heading);
    c.Range(key + ".heading_tol_deg", w.heading_tolerance, units::kRadiansPerDegree, 0,
            std::numbers::pi, false, "a tolerance in degrees within (0, 180]");
    if (x_ok && y_ok) {
      if (chamber && !chamber->Contains(w.position)) {
        c.Add(key, "the waypoint (" + Num(w.position.x() / um) + ", " + Num(w.position.y() / um) +
                       ") um is outside the chamber");
      }
      if (const int k = inside_obstacle(w.position); k >= 0) {
        c.Add(key, "the waypoint's centre is inside obstacles[" + std::to_string(k) + "]");
      }
    }
  }
  if (max_duration) {
    c.Range("max_duration_s", *max_duration, 1.0, 0, kMaxDuration, false, "a duration in s");
  }
  for (ScenarioProblem& p : plant.Problems())
    c.problems.push_back(std::move(p));
  return c.problems;
}

std::vector<ScenarioProblem> PlantOptions::Problems() const {
  Checker c;
  constexpr double um = units::kMetresPerMicrometre;
  constexpr double deg = units::kRadiansPerDegree;
  constexpr double ms = 1e-3;
  c.Range("plant.sway_omega_rad_per_s", sway_angular_velocity, 1.0, 0, 1e3, false,
          "an angular velocity in rad/s");
  c.Range("plant.sway_amplitude", sway_amplitude, 1.0, 0, 100, true, "the ratio V_Ybar / V_Xbar");
  c.Range("plant.sway_omega_spread", sway_angular_velocity_spread, 1.0, 0, 0.9, true,
          "a fraction in [0, 0.9]");
  c.Range("plant.sway_amplitude_spread", sway_amplitude_spread, 1.0, 0, 0.9, true,
          "a fraction in [0, 0.9]");
  c.Range("plant.noise_magnitude", noise_magnitude, 1.0, 0, 1.0, true,
          "a noise magnitude in 1/sqrt(s)");
  c.Range("plant.mismatch_fraction", mismatch_fraction, 1.0, 0, 0.5, true,
          "a fraction in [0, 0.5]");
  c.Range("plant.start_error_um", start_error, um, 0, 1e-2, true, "a distance in um");
  c.Range("plant.start_error_deg", start_heading_error, deg, 0, std::numbers::pi, true,
          "an angle in degrees within [0, 180]");
  c.Range("plant.response_lag_ms", response_lag, ms, 0, 100.0, true, "a time in ms");
  const bool actuator_ok =
      c.Range("plant.actuator_hz", actuator_rate, 1.0, 0, 1e5, false, "a rate in Hz");
  const bool camera_ok =
      c.Range("plant.camera_hz", camera_rate, 1.0, 0, 1e5, false, "a rate in Hz");
  if (actuator_ok && camera_ok && camera_rate > actuator_rate * (1 + 1e-12)) {
    c.Add("plant.camera_hz", "the camera (" + Num(camera_rate) +
                                 " Hz) cannot be faster than the electrodes (plant.actuator_hz = " +
                                 Num(actuator_rate) + " Hz): frames are taken at control ticks");
  }
  c.Range("plant.camera_latency_ms", camera_latency, ms, 0, 10.0, true, "a time in ms");
  c.Range("plant.position_noise_um", position_noise, um, 0, 1e-2, true, "a distance in um");
  c.Range("plant.angle_noise_deg", angle_noise, deg, 0, std::numbers::pi, true,
          "an angle in degrees within [0, 180]");
  return c.problems;
}

void PlantOptions::Validate() const {
  const auto problems = Problems();
  if (!problems.empty()) {
    throw ScenarioError(problems.front().key + ": " + problems.front().message);
  }
}

void Scenario::Validate() const {
  const auto problems = Problems();
  if (!problems.empty()) {
    throw ScenarioError(problems.front().key + ": " + problems.front().message);
  }
}

Eigen::Vector2d Scenario::StartActingField() const {
  if (start_acting_field) return *start_acting_field;
  return start_field.value_or(Eigen::Vector2d::Zero());
}

double SegmentDistance(const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                       const Eigen::Vector2d& p) noexcept {
  const Eigen::Vector2d d = b - a;
  const double len2 = d.squaredNorm();
  const double s = len2 > 0.0 ? std::clamp((p - a).dot(d) / len2, 0.0, 1.0) : 0.0;
  return (a + s * d - p).norm();
}

}  // namespace galvaplan::model
