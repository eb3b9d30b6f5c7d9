#include "galvaplan/model/ludloff_geometry.hpp"

#include <Eigen/Geometry>
#include <cmath>

namespace galvaplan::model {
namespace {

// Unit tangent of the ellipse x²/L² + y²/R² = 1 at (x, y), oriented toward +x (anterior).
Eigen::Vector2d AnteriorTangent(double L, double R, double x, double y) {
  const Eigen::Vector2d normal(x / (L * L), y / (R * R));
  Eigen::Vector2d tangent(normal.y(), -normal.x());
  if (tangent.x() < 0.0) tangent = -tangent;
  return tangent.normalized();
}

}  // namespace

LudloffGeometry ConstructLudloffGeometry(const CellParameters& params, double theta) {
  params.Validate();
  const double L = params.half_length, R = params.half_width, l = params.boundary_offset;
  const double s = std::sin(theta), c = std::cos(theta);
  LudloffGeometry g;
  g.theta = theta;

  // Intersections of 𝓛 and 𝓔. 𝓛 is parametrized as p(t) = l n + t n⊥ with n = (cos θ, sin θ)
  // its unit normal and n⊥ = (−sin θ, cos θ); on 𝓔 this gives A t² + B t + C = 0 with C < 0
  // (l < R), so the discriminant B² − 4AC has no cancellation. The x of p(t) solves Eq. 3.
  // (Solving Eq. 3 for x directly loses ~8 digits near θ = 0, π, where its roots nearly merge.)
  const double A = s * s / (L * L) + c * c / (R * R);
  const double B = 2.0 * l * c * s * (1.0 / (R * R) - 1.0 / (L * L));
  const double C = l * l * (c * c / (L * L) + s * s / (R * R)) - 1.0;
  const double root = std::sqrt(B * B - 4.0 * A * C);
  const double q = -0.5 * (B + (B >= 0.0 ? root : -root));  // |q| ≥ root/2 > 0
  const double t1 = q / A, t2 = C / q;
  // The two points: x = l c − t s, y = l s + t c. x₊ belongs to the larger y.
  const double y1 = l * s + t1 * c, y2 = l * s + t2 * c;
  const double t_plus = y1 >= y2 ? t1 : t2, t_minus = y1 >= y2 ? t2 : t1;
  g.x_plus = l * c - t_plus * s;
  g.x_minus = l * c - t_minus * s;
  // The chord's extent along x, from the chord vector (t₋ − t₊) n⊥ without cancellation:
  // |x₋ − x₊| = |s| |t₋ − t₊| = |s| √(B² − 4AC) / A.
  const double chord_x = std::abs(s) * root / A;
  g.x_a = l * c + s * B / (2.0 * A);  // midpoint: x at t = (t₁ + t₂)/2 = −B/(2A)
  g.y_a = (R / L) * std::sqrt(std::max(0.0, L * L - g.x_a * g.x_a));
  const double sign_theta = theta > 0.0 ? 1.0 : (theta < 0.0 ? -1.0 : 0.0);
  g.w = sign_theta * chord_x;
  g.site1 = {g.x_a, g.y_a};
  g.site2 = {g.x_a, -g.y_a};
  g.direction1 = -AnteriorTangent(L, R, g.x_a, g.y_a);  // reverse beating
  g.direction2 = AnteriorTangent(L, R, g.x_a, -g.y_a);  // normal beating
  return g;
}

double TorqueByConstruction(const CellParameters& params, double relative_angle,
                            double field_magnitude) {
  if (!(field_magnitude > 0.0)) return 0.0;
  const LudloffGeometry g = ConstructLudloffGeometry(params, -relative_angle);
  const double fn = (1.0 + params.beta * field_magnitude) * params.f0n;
  const auto lift = [](const Eigen::Vector2d& v) { return Eigen::Vector3d(v.x(), v.y(), 0.0); };
  const Eigen::Vector3d f1 = fn * g.w * lift(g.direction1);
  const Eigen::Vector3d f2 = fn * g.w * lift(g.direction2);
  const Eigen::Vector3d tau = lift(g.site1).cross(f1) + lift(g.site2).cross(f2);
  return tau.z();
}

}  // namespace galvaplan::model
