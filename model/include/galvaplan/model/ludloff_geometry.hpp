// The geometric construction of the Ludloff torque, step by step (Ogawa et al. 2006, Sec. 2.3,
// Fig. 4, Appendix B). This is the reference the closed form of ludloff_forces.hpp is tested
// against; use LudloffForces in computations.
//
// In the cell frame (x along the cell axis) the field makes the angle θ = −φ. The boundary plane
//   𝓛 : x cos θ + y sin θ = l      (Eq. 2, y = −x / tan θ + l / sin θ)
// meets the ellipse 𝓔 : x²/L² + y²/R² = 1 (Eq. 1) where
//   (R² sin²θ + L² cos²θ) x² − 2 l L² cos θ · x + l² L² − R² L² sin²θ = 0.      (Eq. 3)
// x₊ is the root whose intersection point has the larger y, x₋ the other (computed from a
// parametrization of 𝓛 that stays well conditioned where the roots nearly merge). The sites of
// action are P1 = (x_a, y_a) and P2 = (x_a, −y_a), x_a = (x₊ + x₋)/2 (Eq. 4), y_a = (R/L)√(L² −
// x_a²). The forces are tangent to the ellipse there: e1 = −m1 (reverse beating, cathodal side), e2
// = m2 (normal beating), m_i the unit tangents pointing anterior (+x). Their magnitude is f n w
// with w the signed trapezoid height, |w| = |x₋ − x₊| and sign(w) = sign(θ) (Appendix B: "the sign
// of w is properly set to match consistency of the physical dynamics"). Then
//   τ = (r1 × F1 + r2 × F2)·ẑ,  F_i = f n w e_i,  r_i = OP_i.
#pragma once

#include <Eigen/Core>

#include "galvaplan/model/cell_parameters.hpp"

namespace galvaplan::model {

struct LudloffGeometry {
  double theta = 0.0;    ///< field angle in the cell frame [rad], θ = −φ
  double x_plus = 0.0;   ///< root of Eq. 3 at the intersection with the larger y [m]
  double x_minus = 0.0;  ///< root of Eq. 3 at the intersection with the smaller y [m]
  double x_a = 0.0;      ///< x of the sites of action [m]
  double y_a = 0.0;      ///< y of P1 (≥ 0) [m]
  double w = 0.0;        ///< signed trapezoid height, sign(θ)·|x₋ − x₊| [m]
  Eigen::Vector2d site1 = Eigen::Vector2d::Zero();       ///< P1 = (x_a, y_a)
  Eigen::Vector2d site2 = Eigen::Vector2d::Zero();       ///< P2 = (x_a, −y_a)
  Eigen::Vector2d direction1 = Eigen::Vector2d::Zero();  ///< e1 (reverse beating)
  Eigen::Vector2d direction2 = Eigen::Vector2d::Zero();  ///< e2 (normal beating)
};

/// The construction above for field angle θ in the cell frame. Throws std::invalid_argument on
/// invalid parameters.
LudloffGeometry ConstructLudloffGeometry(const CellParameters& params, double theta);

/// τ_z [N·m] by the construction: 3-D cross products r_i × F_i, f n = (1 + β|E|) f0n.
/// `relative_angle` is φ (heading minus field direction). Zero at |E| = 0 (regular state).
double TorqueByConstruction(const CellParameters& params, double relative_angle,
                            double field_magnitude);

}  // namespace galvaplan::model
