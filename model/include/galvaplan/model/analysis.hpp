// Analysis of the model (Ogawa et al. 2006, Sec. 3.2–3.3): the linearization at φ = 0, the
// rotational potential and terminal speeds.
//
// Linearization (Sec. 3.3). Near φ = 0, τ ≈ Q φ with
//   Q = dτ/dφ|₀ = −4 R² L f n √(L² − l²) / √(L⁴ − L² l² + R² l²),
// and the rotation obeys  q̃̇ = Ã q̃,  q̃ = (φ, φ̇),  Ã = [[0, 1], [Q/I, −D'/I]],  with eigenvalues
//   λ₁,₂ = (−D' ± √(D'² + 4 I Q)) / (2 I):  λ₁ + λ₂ = −D'/I < 0,  λ₁ λ₂ = −Q/I > 0.
//
// Potential (Sec. 3.3, Fig. 6). τ = −∂U/∂φ, U(0) = 0:  U(φ) = −∫₀^φ τ(ϕ) dϕ, integrated by
// composite 5-point Gauss–Legendre on panels of at most 1° (τ is smooth: the error is far below
// double precision relative to U's scale).
//
// Tightest turn. With the field held at a fixed angle a from the heading (turning with the cell),
// the overdamped cell (Eq. 8 without inertia) swims a circle of radius v(a)/|φ̇(a)|; over a, the
// smallest such radius is the tightest turn at that |E|. Left turns (φ̇ > 0); right turns are the
// mirror image (the model is symmetric under reflection in the heading).
//
// Terminal speed. With the heading held fixed, Eq. 8 relaxes to Ẋ = F e / D; the speed
// F(φ, |E|)/D at relative angle φ (Eq. 11 at φ = 0, |E| = 0 gives the regular speed v0).
#pragma once

#include <Eigen/Core>
#include <complex>
#include <vector>

#include "galvaplan/model/cell_parameters.hpp"
#include "galvaplan/model/ludloff_forces.hpp"

namespace galvaplan::model {

struct AlignmentLinearization {
  double torque_slope = 0.0;                                ///< Q [N·m/rad]
  Eigen::Matrix2d system_matrix = Eigen::Matrix2d::Zero();  ///< Ã
  std::complex<double> eigenvalue1;  ///< (−D' + √(D'² + 4IQ)) / 2I [1/s]
  std::complex<double> eigenvalue2;  ///< (−D' − √(D'² + 4IQ)) / 2I [1/s]
};

/// Q of Sec. 3.3 in closed form [N·m/rad] for field magnitude |E| > 0 [V/m].
double TorqueSlopeAtAlignment(const CellParameters& params, double field_magnitude);

/// The linearization of the rotation at φ = 0 for |E| > 0 [V/m]. Throws std::invalid_argument on
/// invalid parameters or |E| ≤ 0 (the torque, hence Q, is defined only for E ≠ 0).
AlignmentLinearization LinearizeAtAlignment(const CellParameters& params, double field_magnitude);

/// U(φ) = −∫₀^φ τ [J] for relative angle φ [rad] and |E| [V/m].
double RotationalPotential(const LudloffForces& forces, double relative_angle,
                           double field_magnitude);

/// F(φ, |E|) / D [m/s]: the steady speed at fixed relative angle φ [rad] and |E| [V/m].
double TerminalSpeed(const CellParameters& params, double relative_angle, double field_magnitude);

struct TightestTurn {
  double radius = 0.0;       ///< v / φ̇ at field_angle [m]
  double field_angle = 0.0;  ///< the field's angle from the heading, counter-clockwise [rad]
  double speed = 0.0;        ///< v [m/s]
  double turn_rate = 0.0;    ///< φ̇ > 0 [rad/s]
};

/// The tightest left turn at |E| > 0 [V/m], over field angles on a 0.05° grid. Throws
/// std::invalid_argument on invalid parameters or |E| ≤ 0.
TightestTurn TightestLeftTurn(const CellParameters& params, double field_magnitude);

/// Length [m] of the shortest path from the origin, heading +x, to the point (x, y) [m] that turns
/// left on a circle of radius r [m] and then goes straight; +∞ when the point is inside that
/// circle. Writes the turn's angle in [0, 2π) (= the heading on arrival) to *turn_angle. Right
/// turns: call with −y.
double TurnThenStraight(double x, double y, double r, double* turn_angle);

/// Length [m] of the two-arc path from the origin, heading +x, to a point (x, y) [m] inside the
/// left circle of radius r [m] (centre (0, r)), which no left turn reaches: a right arc by
/// *away, the least that lets a left arc of radius r through the point (tangent to the first at
/// the switch), then that left arc by *toward, both in [0, 2π); the heading on arrival is
/// *toward − *away. With a = *away the left circle's centre is c(a) = (2r sin a, 2r cos a − r),
/// and |(x, y) − c(a)| = r gives (r + y) cos a + x sin a = (x² + y² + 2ry + 4r²) / 4r, whose
/// least positive root is atan2(x, r + y) + acos(that / hypot(x, r + y)). +∞ when the point is
/// not inside the circle. Points inside the right circle: call with −y (the arcs then turn left,
/// then right).
double AwayThenToward(double x, double y, double r, double* away, double* toward);

/// One row of the torque/propulsion/potential profile (Figs. 5 and 6).
struct ProfileSample {
  double relative_angle = 0.0;  ///< φ [rad]
  double torque = 0.0;          ///< τ_z [N·m]
  double propulsion = 0.0;      ///< F [N]
  double potential = 0.0;       ///< U [J]
};

/// Profile at `count` ≥ 2 angles evenly spaced over [−π, π] (both ends included).
std::vector<ProfileSample> ForceProfile(const CellParameters& params, double field_magnitude,
                                        int count);

}  // namespace galvaplan::model
