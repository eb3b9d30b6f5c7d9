#include "galvaplan/model/ludloff_forces.hpp"

#include <Eigen/Core>
#include <cmath>
#include <stdexcept>
#include <unsupported/Eigen/AutoDiff>

namespace galvaplan::model {

LudloffForces::LudloffForces(const CellParameters& params, double kink_smoothing)
    : params_(params) {
  params_.Validate();
  if (!std::isfinite(kink_smoothing) || kink_smoothing < 0.0 || kink_smoothing > 0.5) {
    throw std::invalid_argument("LudloffForces: kink_smoothing must be in [0, 0.5]");
  }
  shape_ = MakeShape(params_.half_length, params_.half_width, params_.boundary_offset, params_.f0n,
                     params_.beta, kink_smoothing);
}

double LudloffForces::KinkAngle() const {
  return std::acos(params_.boundary_offset / params_.half_length);
}

CiliaryForceDerivatives LudloffForces::EvaluateWithDerivatives(double cos_angle, double sin_angle,
                                                               double field_magnitude) const {
  CiliaryForceDerivatives d;
  if (!(field_magnitude > 0.0)) {
    d.propulsion = shape_.regular_propulsion;
    return d;
  }
  if (shape_.kink_band > 0.0) {
    // The smoothed blend: differentiate the closed form itself (forward mode in φ and |E|).
    using Ad = Eigen::AutoDiffScalar<Eigen::Vector2d>;
    const double phi = std::atan2(sin_angle, cos_angle);
    const Ad angle(phi, 2, 0), magnitude(field_magnitude, 2, 1);
    const auto f = EvaluateT<Ad>(cos(angle), sin(angle), magnitude);
    d.torque = f.torque.value();
    d.dtorque_dangle = f.torque.derivatives()[0];
    d.dtorque_dmagnitude = f.torque.derivatives()[1];
    d.propulsion = f.propulsion.value();
    d.dpropulsion_dangle = f.propulsion.derivatives()[0];
    d.dpropulsion_dmagnitude = f.propulsion.derivatives()[1];
    return d;
  }
  const double scale = 1.0 + shape_.beta * field_magnitude;
  const double nf = shape_.f0n * scale;
  const double dnf_dmag = shape_.f0n * shape_.beta;
  const double c = cos_angle, s = sin_angle;
  const double cc = c * c;
  // Δ, g = Δ − l², h = Δ² − a l² c² and their φ-derivatives (dc/dφ = −s, ds/dφ = c).
  const double delta = shape_.r2 + shape_.a * cc;
  const double ddelta = -2.0 * shape_.a * s * c;
  const double g = delta - shape_.l2;
  const double h = delta * delta - shape_.al2 * cc;
  const double dh = 2.0 * delta * ddelta + 2.0 * shape_.al2 * s * c;
  const double r = std::sqrt(g / h);
  const double dr = 0.5 * r * (ddelta / g - dh / h);

  const double k = shape_.torque_coefficient;
  d.torque = -k * nf * s * r;
  d.dtorque_dangle = -k * nf * (c * r + s * dr);
  d.dtorque_dmagnitude = -k * dnf_dmag * s * r;

  double shape = 0.0, dshape = 0.0;  // F = nf · shape(φ)
  if (shape_.big_l2 * cc > shape_.l2) {
    // F = 2 nf l L² |c| / Δ
    const double sign_c = c >= 0.0 ? 1.0 : -1.0;
    shape = 2.0 * shape_.l_big_l2 * std::abs(c) / delta;
    dshape = 2.0 * shape_.l_big_l2 * (-sign_c * s / delta - std::abs(c) * ddelta / (delta * delta));
  } else {
    // F = nf (2L − |w|),  |w| = 2RL |s| √g / Δ
    const double sign_s = s >= 0.0 ? 1.0 : -1.0;
    const double sqrt_g = std::sqrt(g);
    const double abs_w = shape_.two_rl * std::abs(s) * sqrt_g / delta;
    const double dabs_w = shape_.two_rl * (sign_s * c * sqrt_g / delta +
                                           std::abs(s) * ddelta / (2.0 * sqrt_g * delta) -
                                           std::abs(s) * sqrt_g * ddelta / (delta * delta));
    shape = shape_.two_l - abs_w;
    dshape = -dabs_w;
  }
  d.propulsion = nf * shape;
  d.dpropulsion_dangle = nf * dshape;
  d.dpropulsion_dmagnitude = dnf_dmag * shape;
  return d;
}

}  // namespace galvaplan::model
