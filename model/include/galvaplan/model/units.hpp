// Unit conversions at the edges (files, command line, plots). Inside the library everything is
// SI (docs/architecture.md, units and conventions): m, s, V/m, rad. Files and flags use µm, s, V/cm
// and degrees.
#pragma once

#include <numbers>

namespace galvaplan::model::units {

inline constexpr double kMetresPerMicrometre = 1.0e-6;
inline constexpr double kVoltsPerMetrePerVoltPerCentimetre = 100.0;
inline constexpr double kRadiansPerDegree = std::numbers::pi / 180.0;

constexpr double FromMicrometres(double um) {
  return um * kMetresPerMicrometre;
}
constexpr double ToMicrometres(double m) {
  return m / kMetresPerMicrometre;
}
constexpr double FromVoltsPerCentimetre(double v_per_cm) {
  return v_per_cm * kVoltsPerMetrePerVoltPerCentimetre;
}
constexpr double ToVoltsPerCentimetre(double v_per_m) {
  return v_per_m / kVoltsPerMetrePerVoltPerCentimetre;
}
constexpr double FromDegrees(double deg) {
  return deg * kRadiansPerDegree;
}
constexpr double ToDegrees(double rad) {
  return rad / kRadiansPerDegree;
}

}  // namespace galvaplan::model::units
