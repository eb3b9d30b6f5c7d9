// The applied field as a lab-frame vector and the cell's angle relative to it
// (docs/architecture.md, units and conventions).
//
//   E = (Ex, Ey) [V/m],  |E| = √(Ex² + Ey²),  ψ = atan2(Ey, Ex)
//   relative angle φ_rel = wrap(φ − ψ) ∈ (−π, π],  φ the heading of the cell axis.
//
// The paper writes the model for a field along +X (cathode at +X), where φ_rel = φ. For any
// other direction only φ − ψ enters, and only through cos φ_rel and sin φ_rel:
//   cos φ_rel = (Ex cos φ + Ey sin φ)/|E|,   sin φ_rel = (Ex sin φ − Ey cos φ)/|E|,
// so no wrapping or atan2 is needed in the dynamics. At |E| = 0 the direction is undefined and
// the cell is in the regular state (no torque; see ludloff_forces.hpp).
#pragma once

#include <cmath>
#include <numbers>

namespace galvaplan::model {

/// Wraps an angle [rad] to (−π, π].
inline double WrapAngle(double angle) {
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  double wrapped = std::remainder(angle, kTwoPi);  // [−π, π]
  if (wrapped <= -std::numbers::pi) wrapped += kTwoPi;
  return wrapped;
}

/// Magnitude of the field and the cell's angle relative to it, as cosine and sine.
struct RelativeField {
  double magnitude = 0.0;  ///< |E| [V/m]
  double cos_angle = 1.0;  ///< cos(φ − ψ); 1 when |E| = 0
  double sin_angle = 0.0;  ///< sin(φ − ψ); 0 when |E| = 0
};

/// Relative field for a cell whose heading has cosine `cos_heading` and sine `sin_heading`.
inline RelativeField RelativeTo(double cos_heading, double sin_heading, double ex, double ey) {
  RelativeField r;
  r.magnitude = std::sqrt(ex * ex + ey * ey);
  if (r.magnitude > 0.0) {
    const double inv = 1.0 / r.magnitude;
    r.cos_angle = (ex * cos_heading + ey * sin_heading) * inv;
    r.sin_angle = (ex * sin_heading - ey * cos_heading) * inv;
  }
  return r;
}

/// Relative angle φ − ψ wrapped to (−π, π]; 0 when |E| = 0.
inline double RelativeAngle(double heading, double ex, double ey) {
  if (ex == 0.0 && ey == 0.0) return 0.0;
  return WrapAngle(heading - std::atan2(ey, ex));
}

}  // namespace galvaplan::model
