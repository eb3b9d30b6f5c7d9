#include "galvaplan/model/dynamics.hpp"

#include <cmath>

namespace galvaplan::model {
namespace {

// Chain rule from (φ_rel, |E|) to (Ex, Ey): returns (∂/∂Ex, ∂/∂Ey) of a quantity whose
// partials are d_angle = ∂/∂φ_rel and d_magnitude = ∂/∂|E|.
Eigen::RowVector2d FieldGradient(const FieldVector& e, double magnitude, double d_angle,
                                 double d_magnitude) {
  if (!(magnitude > 0.0)) return Eigen::RowVector2d::Zero();
  const double inv = 1.0 / magnitude;
  const double inv2 = inv * inv;
  return {d_angle * e.y() * inv2 + d_magnitude * e.x() * inv,
          -d_angle * e.x() * inv2 + d_magnitude * e.y() * inv};
}

}  // namespace

// ---------------------------------------------------------------------------------------------
OverdampedDynamics::OverdampedDynamics(const CellParameters& params, double kink_smoothing)
    : forces_(params, kink_smoothing),
      drag_(params.TranslationalDrag()),
      rotational_drag_(params.RotationalDrag()),
      inv_drag_(1.0 / drag_),
      inv_rotational_drag_(1.0 / rotational_drag_) {}

OverdampedDynamics::State OverdampedDynamics::Rates(double heading,
                                                    const FieldVector& field) const {
  return RatesT<double>(heading, field.x(), field.y());
}

void OverdampedDynamics::Linearize(const State& x, const FieldVector& field, State* derivative,
                                   StateJacobian* dfdx, FieldJacobian* dfde) const {
  const double c = std::cos(x[kHeading]), s = std::sin(x[kHeading]);
  const RelativeField rel = RelativeTo(c, s, field.x(), field.y());
  const CiliaryForceDerivatives d =
      forces_.EvaluateWithDerivatives(rel.cos_angle, rel.sin_angle, rel.magnitude);
  if (derivative) {
    const double speed = d.propulsion * inv_drag_;
    *derivative = {speed * c, speed * s, d.torque * inv_rotational_drag_};
  }
  if (dfdx) {
    dfdx->setZero();
    (*dfdx)(kX, kHeading) = (d.dpropulsion_dangle * c - d.propulsion * s) * inv_drag_;
    (*dfdx)(kY, kHeading) = (d.dpropulsion_dangle * s + d.propulsion * c) * inv_drag_;
    (*dfdx)(kHeading, kHeading) = d.dtorque_dangle * inv_rotational_drag_;
  }
  if (dfde) {
    const Eigen::RowVector2d dF =
        FieldGradient(field, rel.magnitude, d.dpropulsion_dangle, d.dpropulsion_dmagnitude);
    const Eigen::RowVector2d dT =
        FieldGradient(field, rel.magnitude, d.dtorque_dangle, d.dtorque_dmagnitude);
    dfde->row(kX) = dF * (c * inv_drag_);
    dfde->row(kY) = dF * (s * inv_drag_);
    dfde->row(kHeading) = dT * inv_rotational_drag_;
  }
}

// ---------------------------------------------------------------------------------------------
FullDynamics::FullDynamics(const CellParameters& params)
    : forces_(params),
      mass_(params.Mass()),
      inertia_(params.MomentOfInertia()),
      translational_rate_(params.TranslationalDrag() / mass_),
      rotational_rate_(params.RotationalDrag() / inertia_),
      inv_mass_(1.0 / mass_),
      inv_inertia_(1.0 / inertia_) {}

FullDynamics::State FullDynamics::AtRest(double x, double y, double heading) {
  State q = State::Zero();
  q[kX] = x;
  q[kY] = y;
  q[kHeading] = heading;
  return q;
}

Eigen::Vector3d FullDynamics::Forcing(double heading, const FieldVector& field) const {
  const double c = std::cos(heading), s = std::sin(heading);
  const RelativeField rel = RelativeTo(c, s, field.x(), field.y());
  const CiliaryForces f = forces_.Evaluate(rel.cos_angle, rel.sin_angle, rel.magnitude);
  const double a = f.propulsion * inv_mass_;
  return {a * c, a * s, f.torque * inv_inertia_};
}

FullDynamics::State FullDynamics::Derivative(const State& q, const FieldVector& field) const {
  const Eigen::Vector3d b = Forcing(q[kHeading], field);
  State qdot;
  qdot[kX] = q[kVelocityX];
  qdot[kY] = q[kVelocityY];
  qdot[kVelocityX] = b[0] - translational_rate_ * q[kVelocityX];
  qdot[kVelocityY] = b[1] - translational_rate_ * q[kVelocityY];
  qdot[kHeading] = q[kAngularVelocity];
  qdot[kAngularVelocity] = b[2] - rotational_rate_ * q[kAngularVelocity];
  return qdot;
}

void FullDynamics::Linearize(const State& q, const FieldVector& field, State* derivative,
                             StateJacobian* dfdq, FieldJacobian* dfde) const {
  const double c = std::cos(q[kHeading]), s = std::sin(q[kHeading]);
  const RelativeField rel = RelativeTo(c, s, field.x(), field.y());
  const CiliaryForceDerivatives d =
      forces_.EvaluateWithDerivatives(rel.cos_angle, rel.sin_angle, rel.magnitude);
  if (derivative) {
    const double a = d.propulsion * inv_mass_;
    (*derivative)[kX] = q[kVelocityX];
    (*derivative)[kY] = q[kVelocityY];
    (*derivative)[kVelocityX] = a * c - translational_rate_ * q[kVelocityX];
    (*derivative)[kVelocityY] = a * s - translational_rate_ * q[kVelocityY];
    (*derivative)[kHeading] = q[kAngularVelocity];
    (*derivative)[kAngularVelocity] =
        d.torque * inv_inertia_ - rotational_rate_ * q[kAngularVelocity];
  }
  if (dfdq) {
    StateJacobian& J = *dfdq;
    J.setZero();
    J(kX, kVelocityX) = 1.0;
    J(kY, kVelocityY) = 1.0;
    J(kVelocityX, kVelocityX) = -translational_rate_;
    J(kVelocityY, kVelocityY) = -translational_rate_;
    J(kVelocityX, kHeading) = (d.dpropulsion_dangle * c - d.propulsion * s) * inv_mass_;
    J(kVelocityY, kHeading) = (d.dpropulsion_dangle * s + d.propulsion * c) * inv_mass_;
    J(kHeading, kAngularVelocity) = 1.0;
    J(kAngularVelocity, kHeading) = d.dtorque_dangle * inv_inertia_;
    J(kAngularVelocity, kAngularVelocity) = -rotational_rate_;
  }
  if (dfde) {
    const Eigen::RowVector2d dF =
        FieldGradient(field, rel.magnitude, d.dpropulsion_dangle, d.dpropulsion_dmagnitude);
    const Eigen::RowVector2d dT =
        FieldGradient(field, rel.magnitude, d.dtorque_dangle, d.dtorque_dmagnitude);
    dfde->setZero();
    dfde->row(kVelocityX) = dF * (c * inv_mass_);
    dfde->row(kVelocityY) = dF * (s * inv_mass_);
    dfde->row(kAngularVelocity) = dT * inv_inertia_;
  }
}

}  // namespace galvaplan::model
