#include "galvaplan/model/analysis.hpp"

#include "galvaplan/model/dynamics.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

namespace galvaplan::model {
namespace {

// 5-point Gauss–Legendre nodes and weights on [−1, 1].
constexpr std::array<double, 5> kGaussNodes = {0.0, -0.5384693101056831, 0.5384693101056831,
                                               -0.9061798459386640, 0.9061798459386640};
constexpr std::array<double, 5> kGaussWeights = {0.5688888888888889, 0.4786286704993665,
                                                 0.4786286704993665, 0.2369268850561891,
                                                 0.2369268850561891};
constexpr double kMaxPanel = std::numbers::pi / 180.0;

}  // namespace

double TorqueSlopeAtAlignment(const CellParameters& params, double field_magnitude) {
  params.Validate();
  const double L = params.half_length, R = params.half_width, l = params.boundary_offset;
  const double fn = (1.0 + params.beta * field_magnitude) * params.f0n;
  return -4.0 * R * R * L * fn * std::sqrt(L * L - l * l) /
         std::sqrt(L * L * L * L - L * L * l * l + R * R * l * l);
}

AlignmentLinearization LinearizeAtAlignment(const CellParameters& params, double field_magnitude) {
  if (!std::isfinite(field_magnitude) || field_magnitude <= 0.0) {
    throw std::invalid_argument(
        "LinearizeAtAlignment: field_magnitude must be finite and > 0 (the torque is defined "
        "only for E != 0)");
  }
  AlignmentLinearization lin;
  lin.torque_slope = TorqueSlopeAtAlignment(params, field_magnitude);
  const double I = params.MomentOfInertia(), Dr = params.RotationalDrag();
  lin.system_matrix << 0.0, 1.0, lin.torque_slope / I, -Dr / I;
  const std::complex<double> root =
      std::sqrt(std::complex<double>(Dr * Dr + 4.0 * I * lin.torque_slope));
  lin.eigenvalue1 = (-Dr + root) / (2.0 * I);
  lin.eigenvalue2 = (-Dr - root) / (2.0 * I);
  return lin;
}

double RotationalPotential(const LudloffForces& forces, double relative_angle,
                           double field_magnitude) {
  if (relative_angle == 0.0) return 0.0;
  const int panels = std::max(1, static_cast<int>(std::ceil(std::abs(relative_angle) / kMaxPanel)));
  const double width = relative_angle / panels;
  double integral = 0.0;
  for (int p = 0; p < panels; ++p) {
    const double mid = (p + 0.5) * width;
    double panel = 0.0;
    for (std::size_t k = 0; k < kGaussNodes.size(); ++k) {
      panel +=
          kGaussWeights[k] * forces.Torque(mid + 0.5 * width * kGaussNodes[k], field_magnitude);
    }
    integral += 0.5 * width * panel;
  }
  return -integral;
}

double TerminalSpeed(const CellParameters& params, double relative_angle, double field_magnitude) {
  const LudloffForces forces(params);
  return forces.Propulsion(relative_angle, field_magnitude) / params.TranslationalDrag();
}

TightestTurn TightestLeftTurn(const CellParameters& params, double field_magnitude) {
  if (!(field_magnitude > 0.0 && std::isfinite(field_magnitude))) {
    throw std::invalid_argument("TightestLeftTurn: field_magnitude must be positive and finite");
  }
  const OverdampedDynamics dynamics(params);
  TightestTurn best;
  best.radius = std::numeric_limits<double>::infinity();
  constexpr int kSteps = 7200;  // 0.05° over (−π, π)
  for (int i = 1; i < kSteps; ++i) {
    const double a = std::numbers::pi * (2.0 * i - kSteps) / kSteps;
    const auto r = dynamics.Rates(
        0.0, FieldVector(field_magnitude * std::cos(a), field_magnitude * std::sin(a)));
    if (!(r[2] > 0.0)) continue;
    const double speed = std::hypot(r[0], r[1]);
    if (speed / r[2] < best.radius) best = {speed / r[2], a, speed, r[2]};
  }
  return best;
}

double TurnThenStraight(double x, double y, double r, double* turn_angle) {
  const double vx = x, vy = y - r;  // from the circle's centre (0, r)
  const double dc2 = vx * vx + vy * vy;
  if (dc2 < r * r) return std::numeric_limits<double>::infinity();
  const double t = std::sqrt(dc2 - r * r);  // the tangent's length
  double alpha = std::atan2(vy, vx) + std::atan2(r, t);
  alpha = std::fmod(alpha + 4.0 * std::numbers::pi, 2.0 * std::numbers::pi);
  // A point dead ahead gives −0 + rounding: that is no turn, not a full circle.
  if (alpha > 2.0 * std::numbers::pi - 1e-9) alpha = 0.0;
  *turn_angle = alpha;
  return r * alpha + t;
}

double AwayThenToward(double x, double y, double r, double* away, double* toward) {
  if (x * x + (y - r) * (y - r) >= r * r) return std::numeric_limits<double>::infinity();
  const double a_cos = r + y, a_sin = x;  // (r + y) cos a + x sin a = k
  const double k = (x * x + y * y + 2.0 * r * y + 4.0 * r * r) / (4.0 * r);
  const double a =
      std::atan2(a_sin, a_cos) + std::acos(std::clamp(k / std::hypot(a_cos, a_sin), -1.0, 1.0));
  // From the left circle's centre c(a): to the switch point (r sin a, r cos a − r) and to the
  // point; the left arc runs counter-clockwise from the one to the other.
  const double cx = 2.0 * r * std::sin(a), cy = 2.0 * r * std::cos(a) - r;
  const double ux = -r * std::sin(a), uy = -r * std::cos(a);
  const double vx = x - cx, vy = y - cy;
  double b = std::atan2(ux * vy - uy * vx, ux * vx + uy * vy);
  if (b < 0.0) b += 2.0 * std::numbers::pi;
  *away = a;
  *toward = b;
  return r * (a + b);
}

std::vector<ProfileSample> ForceProfile(const CellParameters& params, double field_magnitude,
                                        int count) {
  if (count < 2) throw std::invalid_argument("ForceProfile: count must be at least 2");
  const LudloffForces forces(params);
  std::vector<ProfileSample> out(static_cast<std::size_t>(count));
  for (int i = 0; i < count; ++i) {
    // Exact endpoints ±π and an exact 0 for odd counts.
    const double phi = std::numbers::pi * (2.0 * i - (count - 1)) / (count - 1);
    ProfileSample& s = out[static_cast<std::size_t>(i)];
    s.relative_angle = phi;
    const CiliaryForces f = forces.EvaluateAtAngle(phi, field_magnitude);
    s.torque = f.torque;
    s.propulsion = f.propulsion;
    s.potential = RotationalPotential(forces, phi, field_magnitude);
  }
  return out;
}

}  // namespace galvaplan::model
