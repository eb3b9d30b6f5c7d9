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
  const double L = params_.half_length, R = params_.half_width, l = params_.boundary_offset;
  f0n_ = params_.f0n;
  beta_ = params_.beta;
  r2_ = R * R;
  big_l2_ = L * L;
  a_ = big_l2_ - r2_;
  l2_ = l * l;
  al2_ = a_ * l2_;
  torque_coefficient_ = 4.0 * L * r2_;
  l_big_l2_ = l * big_l2_;
  two_l_ = 2.0 * L;
  two_rl_ = 2.0 * R * L;
  regular_propulsion_ = 2.0 * f0n_ * l;
  kink_band_ = kink_smoothing * l2_;
}

double LudloffForces::KinkAngle() const {
  return std::acos(params_.boundary_offset / params_.half_length);
}

CiliaryForceDerivatives LudloffForces::EvaluateWithDerivatives(double cos_angle, double sin_angle,
                                                               double field_magnitude) const {
  CiliaryForceDerivatives d;
  if (!(field_magnitude > 0.0)) {
    d.propulsion = regular_propulsion_;
    return d;
  }
  if (kink_band_ > 0.0) {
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
  const double scale = 1.0 + beta_ * field_magnitude;
  const double nf = f0n_ * scale;
  const double dnf_dmag = f0n_ * beta_;
  const double c = cos_angle, s = sin_angle;
  const double cc = c * c;
  // Δ, g = Δ − l², h = Δ² − a l² c² and their φ-derivatives (dc/dφ = −s, ds/dφ = c).
  const double delta = r2_ + a_ * cc;
  const double ddelta = -2.0 * a_ * s * c;
  const double g = delta - l2_;
  const double h = delta * delta - al2_ * cc;
  const double dh = 2.0 * delta * ddelta + 2.0 * al2_ * s * c;
  const double r = std::sqrt(g / h);
  const double dr = 0.5 * r * (ddelta / g - dh / h);

  const double k = torque_coefficient_;
  d.torque = -k * nf * s * r;
  d.dtorque_dangle = -k * nf * (c * r + s * dr);
  d.dtorque_dmagnitude = -k * dnf_dmag * s * r;

  double shape = 0.0, dshape = 0.0;  // F = nf · shape(φ)
  if (big_l2_ * cc > l2_) {
    // F = 2 nf l L² |c| / Δ
    const double sign_c = c >= 0.0 ? 1.0 : -1.0;
    shape = 2.0 * l_big_l2_ * std::abs(c) / delta;
    dshape = 2.0 * l_big_l2_ * (-sign_c * s / delta - std::abs(c) * ddelta / (delta * delta));
  } else {
    // F = nf (2L − |w|),  |w| = 2RL |s| √g / Δ
    const double sign_s = s >= 0.0 ? 1.0 : -1.0;
    const double sqrt_g = std::sqrt(g);
    const double abs_w = two_rl_ * std::abs(s) * sqrt_g / delta;
    const double dabs_w =
        two_rl_ * (sign_s * c * sqrt_g / delta + std::abs(s) * ddelta / (2.0 * sqrt_g * delta) -
                   std::abs(s) * sqrt_g * ddelta / (delta * delta));
    shape = two_l_ - abs_w;
    dshape = -dabs_w;
  }
  d.propulsion = nf * shape;
  d.dpropulsion_dangle = nf * dshape;
  d.dpropulsion_dmagnitude = dnf_dmag * shape;
  return d;
}

}  // namespace galvaplan::model
