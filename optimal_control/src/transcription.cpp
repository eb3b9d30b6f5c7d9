#include "transcription.hpp"

#include "galvaplan/model/analysis.hpp"
#include "galvaplan/model/verification.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <type_traits>
#include <unsupported/Eigen/AutoDiff>

namespace galvaplan::optimal_control::detail {
namespace {

constexpr double kInfinity = 2e19;  // beyond Ipopt's 1e19: no bound
constexpr int kNonlinear = 9;       // (φ_a, ex_a, ey_a, φ_b, ex_b, ey_b, T, t_a, t_b)
constexpr int kUntimed = 7;         // the first seven: all there is without a planned sway
constexpr double kBackOff = 1e-5;   // relative back-off of the field bounds
// Nodes after a given start field without the turn-rate row (node 0, fixed, never has one).
// Leaving five free made fewer re-plans fail on 100 cells each of turn90, the U-turn and
// straight (29 / 36 / 38 % against 37 / 44 / 43 %) for medians 1.52 / 1.49 / 1.30× against
// 1.56 / 1.50 / 1.31×, but was not measured on the other examples (docs/control.md, "The
// turn-rate reserve").
constexpr int kTurnRateFreeStartNodes = 0;

template <int N>
using JetN = Eigen::AutoDiffScalar<Eigen::Matrix<double, N, 1>>;

// φ̄(t) of the planned sway (sway.hpp) at a time of any scalar: doubles, and forward-mode jets
// (φ̄' times the time's derivatives).
struct SpiralAngle {
  const model::SwayPath* path = nullptr;
  double operator()(double t) const { return path->SpiralAngle(t); }
  template <typename D>
  Eigen::AutoDiffScalar<D> operator()(const Eigen::AutoDiffScalar<D>& t) const {
    return Eigen::AutoDiffScalar<D>(path->SpiralAngle(t.value()),
                                    path->SpiralRate(t.value()) * t.derivatives());
  }
};

// ω̂: the peak of |φ̇| over the relative angle at E_max, per unit of (1 + β|E|) (τ ∝ 1 + β|E|,
// Eq. 5), on a 0.05° grid refined by a parabola through the best three points.
double PeakTurnRatePerGain(const model::OverdampedDynamics& dynamics, double e_max, double beta) {
  constexpr int kSteps = 3600;
  const auto rate = [&](double angle) {
    return std::abs(dynamics.RatesT<double>(angle, e_max, 0.0)[2]);
  };
  int best = 1;
  double best_rate = 0.0;
  for (int k = 1; k < kSteps; ++k) {
    const double v = rate(M_PI * k / kSteps);
    if (v > best_rate) {
      best_rate = v;
      best = k;
    }
  }
  const double step = M_PI / kSteps;
  const double lo = rate(step * (best - 1)), hi = rate(step * (best + 1));
  const double curvature = lo - 2.0 * best_rate + hi;
  if (curvature < 0.0) {
    const double x = 0.5 * (lo - hi) / curvature;  // in steps, |x| ≤ 1/2
    best_rate = rate(step * (best + x));
  }
  return best_rate / (1.0 + beta * e_max);
}

}  // namespace

Transcription::Transcription(const model::Scenario& scenario,
                             const CollocationSolver::Options& options, int intervals_per_leg)
    : Transcription(
          scenario, options,
          std::vector<std::vector<double>>(
              scenario.waypoints.size(),
              std::vector<double>(static_cast<std::size_t>(std::max(intervals_per_leg, 0)),
                                  1.0 / std::max(intervals_per_leg, 1)))) {}

Transcription::Transcription(const model::Scenario& scenario,
                             const CollocationSolver::Options& options,
                             std::vector<std::vector<double>> leg_fractions)
    : scenario_(scenario),
      options_(options),
      dynamics_(scenario.cell, options.kink_smoothing),
      legs_(static_cast<int>(scenario.waypoints.size())),
      leg_fractions_(std::move(leg_fractions)) {
  TakeSway(scenario);
  lag_ = scenario.planned_response_lag;
  if (static_cast<int>(leg_fractions_.size()) != legs_) {
    throw std::invalid_argument("collocation needs one mesh per leg");
  }
  for (int k = 0; k < legs_; ++k) {
    const std::vector<double>& f = leg_fractions_[static_cast<std::size_t>(k)];
    if (f.size() < 2) throw std::invalid_argument("collocation needs at least 2 intervals per leg");
    double sum = 0.0;
    for (double x : f) {
      if (!(x > 0.0)) throw std::invalid_argument("collocation: interval fractions must be > 0");
      sum += x;
      fraction_.push_back(x);
      leg_of_interval_.push_back(k);
    }
    if (std::abs(sum - 1.0) > 1e-9) {
      throw std::invalid_argument("collocation: a leg's interval fractions must sum to 1");
    }
    const bool uniform = std::all_of(f.begin(), f.end(), [&](double x) { return x == f[0]; });
    uniform_n_.push_back(uniform ? static_cast<int>(f.size()) : 0);
    for (double x : f)
      divisor_.push_back(uniform ? static_cast<double>(f.size()) : 1.0 / x);
    leg_end_node_.push_back(static_cast<int>(fraction_.size()));
    // Where each node lies in its leg (a node shared by two legs: its place in the earlier one,
    // exactly 1; NodePosition gives 0 for a leg's first node).
    if (node_position_.empty()) node_position_.push_back(0.0);
    double at = 0.0;
    for (double x : f) {
      at += x;
      node_position_.push_back(std::min(at, 1.0));
    }
    node_position_.back() = 1.0;
  }
  if (scenario.field.max_rate) rate_limit_ = *scenario.field.max_rate / kVoltsPerMetrePerUnit;
  TakeCell(scenario.cell);
  const int intervals = this->intervals();
  for (int i = 0; i < intervals; ++i) {
    for (int r = 0; r < 3; ++r)
      AddRow(Kind::kDefect, i, r, 0.0, 0.0);
  }
  if (lagged()) {
    for (int i = 0; i < intervals; ++i) {
      for (int c = 0; c < 2; ++c)
        AddRow(Kind::kLag, i, c, 0.0, 0.0);
    }
  }
  // Bounds are backed off by kBackOff (relative) so that Ipopt's constraint tolerance never
  // turns into a violation that the exact verification reports.
  const double e_min = (1.0 + kBackOff) * scenario.field.min_magnitude / kVoltsPerMetrePerUnit;
  const double e_max = (1.0 - kBackOff) * scenario.field.max_magnitude / kVoltsPerMetrePerUnit;
  rate_limit_ *= 1.0 - kBackOff;
  // A given start field is fixed at node 0 (VariableBounds) and was validated against the
  // unbacked bounds; its row must not make it infeasible by the back-off.
  for (int j = 0; j < nodes(); ++j) {
    if (j == 0 && scenario.start_field) {
      AddRow(Kind::kMagnitude, j, 0, -kInfinity, kInfinity);
    } else {
      AddRow(Kind::kMagnitude, j, 0, e_min * e_min, e_max * e_max);
    }
  }
  // |E| ≥ E_min along each interval, not only at its nodes: the linear field between two nodes
  // dips below its ends' magnitudes when it turns. In Bernstein form |E(s)|² = (1−s)²|E_a|² +
  // 2s(1−s) E_a·E_b + s²|E_b|² ≥ min(|E_a|², E_a·E_b, |E_b|²), so E_a·E_b ≥ E_min² (with the
  // nodes' bounds) guarantees it along the whole interval — smooth and conservative.
  for (int i = 0; i < intervals; ++i)
    AddRow(Kind::kMidMagnitude, i, 0, e_min * e_min, kInfinity);
  if (rate_limit_ > 0.0) {
    for (int i = 0; i < intervals; ++i)
      AddRow(Kind::kRate, i, 0, -kInfinity, 0.0);
  }
  const double shrink = 1.0 - options.waypoint_margin;
  for (int k = 0; k < legs_; ++k) {
    const model::Waypoint& w = scenario.waypoints[static_cast<std::size_t>(k)];
    const double r = shrink * w.radius / kMetresPerUnit;
    AddRow(Kind::kWaypoint, k, LegEndNode(k), -kInfinity, r * r);
    if (w.heading) {
      AddRow(Kind::kHeading, k, LegEndNode(k), std::cos(shrink * w.heading_tolerance), kInfinity);
    }
  }
  for (std::size_t o = 0; o < scenario.obstacles.size(); ++o) {
    const double r = (scenario.obstacles[o].radius + options.obstacle_margin) / kMetresPerUnit;
    for (int j = 1; j < nodes(); ++j)
      AddRow(Kind::kObstacle, static_cast<int>(o), j, r * r, kInfinity);
    for (int i = 0; i < intervals; ++i) {
      AddRow(Kind::kObstacle, static_cast<int>(o), -i - 1, 0.0, kInfinity);
    }
  }
  if (scenario.max_duration) AddRow(Kind::kDuration, 0, 0, -kInfinity, *scenario.max_duration);
  if (sway_) {
    for (int i = 0; i < intervals; ++i)
      AddRow(Kind::kNodeTime, i, 0, 0.0, 0.0);
  }
  if (scenario.turn_rate_fraction < 1.0) {
    // With a given start field (a re-plan's) node 0 is fixed, and the field there is where the
    // tracker left it, possibly in the band round the torque's peak that the bound excludes: the
    // rate limit takes ~0.1–0.2 s to swing it out (20° of a 5 V/cm field at 17.5 V/cm/s), so
    // kTurnRateFreeStartNodes more may be left free.
    // With a lag node 0's acting field is fixed too (the start's), so its row would be constant.
    const int first = scenario.start_field ? kTurnRateFreeStartNodes + 1 : (lagged() ? 1 : 0);
    for (int j = first; j < nodes(); ++j)
      AddRow(Kind::kTurnRate, j, 0, -scenario.turn_rate_fraction, scenario.turn_rate_fraction);
  }

  // Record the sparsity once, at a harmless point.
  Eigen::VectorXd z = Eigen::VectorXd::Constant(num_variables(), 0.5);
  for (int j = 0; j < nodes(); ++j)
    z[Index(j, 3)] = 1.0;
  FillNodeTimes(z);
  jacobian_.Begin(nullptr);
  EmitJacobian(z);
  jacobian_.End();
  hessian_.Begin(nullptr);
  EmitHessian(z, 1.0, Eigen::VectorXd::Ones(num_constraints()));
  hessian_.End();
}

bool Transcription::SameStructure(const model::Scenario& s) const {
  if (s.waypoints.size() != scenario_.waypoints.size()) return false;
  for (std::size_t k = 0; k < s.waypoints.size(); ++k) {
    if (s.waypoints[k].heading.has_value() != scenario_.waypoints[k].heading.has_value()) {
      return false;
    }
  }
  const auto same_chamber = [](const std::optional<model::Chamber>& a,
                               const std::optional<model::Chamber>& b) {
    return a.has_value() == b.has_value() && (!a || (a->x_min == b->x_min && a->x_max == b->x_max &&
                                                     a->y_min == b->y_min && a->y_max == b->y_max));
  };
  bool same_obstacles = s.obstacles.size() == scenario_.obstacles.size();
  for (std::size_t o = 0; same_obstacles && o < s.obstacles.size(); ++o) {
    same_obstacles = s.obstacles[o].centre == scenario_.obstacles[o].centre &&
                     s.obstacles[o].radius == scenario_.obstacles[o].radius;
  }
  return s.start_field.has_value() == scenario_.start_field.has_value() &&
         (s.planned_response_lag > 0.0) == (scenario_.planned_response_lag > 0.0) &&
         s.planned_sway.has_value() == scenario_.planned_sway.has_value() &&
         (s.turn_rate_fraction < 1.0) == (scenario_.turn_rate_fraction < 1.0) &&
         s.max_duration.has_value() == scenario_.max_duration.has_value() && same_obstacles &&
         same_chamber(s.chamber, scenario_.chamber) &&
         s.field.max_magnitude == scenario_.field.max_magnitude &&
         s.field.min_magnitude == scenario_.field.min_magnitude &&
         s.field.max_rate == scenario_.field.max_rate && s.objective == scenario_.objective;
}

void Transcription::SetRoute(const model::Scenario& s) {
  if (!SameStructure(s)) {
    throw std::invalid_argument("Transcription::SetRoute: the scenario's structure differs");
  }
  scenario_.start = s.start;
  scenario_.start_field = s.start_field;
  scenario_.waypoints = s.waypoints;
  scenario_.max_duration = s.max_duration;
  scenario_.planned_sway = s.planned_sway;
  scenario_.turn_rate_fraction = s.turn_rate_fraction;
  scenario_.planned_response_lag = s.planned_response_lag;
  scenario_.start_acting_field = s.start_acting_field;
  lag_ = s.planned_response_lag;
  TakeSway(s);
  TakeCell(s.cell);
  RouteBounds();
}

void Transcription::TakeCell(const model::CellParameters& cell) {
  scenario_.cell = cell;
  dynamics_ = model::OverdampedDynamics(cell, options_.kink_smoothing);
  // The path's curvature is at most 1 / R_min (the tightest turn; the same at every |E|), so
  // between two nodes it bulges from the chord by at most the sagitta ≈ L² / (8 R_min).
  turning_radius_ = model::TightestLeftTurn(cell, scenario_.field.max_magnitude).radius;
  sagitta_coefficient_ = kMetresPerUnit / (8.0 * turning_radius_);
  // ω̂ only where the turn-rate rows use it (SameStructure keeps whether they exist).
  if (scenario_.turn_rate_fraction < 1.0) {
    turn_rate_scale_ = PeakTurnRatePerGain(dynamics_, scenario_.field.max_magnitude, cell.beta);
  }
}

Transcription::TurnRateValue Transcription::TurnRate(const Eigen::VectorXd& z, int node,
                                                     int order) const {
  using J1 = Eigen::AutoDiffScalar<Eigen::Vector3d>;
  using J2 = Eigen::AutoDiffScalar<Eigen::Matrix<J1, 3, 1>>;
  const SwayValue s = sway_ ? Sway(z[TimeIndex(node)]) : SwayValue{};
  const double x[3] = {z[Index(node, 2)] + s.angle, z[Index(node, 3)], z[Index(node, 4)]};
  // g at (ψ, ex, ey) for any scalar: the same operations for the value and both derivatives.
  const auto g_of = [&](const auto& psi, const auto& ex_unit, const auto& ey_unit) {
    using T = std::decay_t<decltype(psi)>;
    using std::sqrt;
    const T ex = T(kVoltsPerMetrePerUnit * ex_unit), ey = T(kVoltsPerMetrePerUnit * ey_unit);
    const T phi_dot = dynamics_.RatesT<T>(psi, ex, ey)[2];
    const T gain = 1.0 + scenario_.cell.beta * sqrt(ex * ex + ey * ey);
    return T(phi_dot / (gain * turn_rate_scale_));
  };
  TurnRateValue out;
  Eigen::Vector3d grad = Eigen::Vector3d::Zero();
  Eigen::Matrix3d hess = Eigen::Matrix3d::Zero();
  if (order == 0) {
    out.g = g_of(x[0], x[1], x[2]);
    return out;
  }
  if (order == 1) {
    J1 v[3];
    for (int k = 0; k < 3; ++k)
      v[k] = J1(x[k], 3, k);
    const J1 g = g_of(v[0], v[1], v[2]);
    out.g = g.value();
    grad = g.derivatives();
  } else {
    J2 v[3];
    for (int k = 0; k < 3; ++k) {
      v[k].value() = J1(x[k], 3, k);
      v[k].derivatives() = Eigen::Matrix<J1, 3, 1>::Constant(J1(0.0));
      v[k].derivatives()[k] = J1(1.0);
    }
    const J2 g = g_of(v[0], v[1], v[2]);
    out.g = g.value().value();
    for (int a = 0; a < 3; ++a) {
      grad[a] = g.derivatives()[a].value();
      for (int b = 0; b < 3; ++b)
        hess(a, b) = g.derivatives()[a].derivatives()[b];
    }
  }
  // Chain rule to (φ, ex, ey, t): ∂ψ/∂φ = 1, ∂ψ/∂t = φ̄', ∂²ψ/∂t² = φ̄''.
  Eigen::Matrix<double, 3, 4> P = Eigen::Matrix<double, 3, 4>::Zero();
  P(0, 0) = 1.0;
  P(0, 3) = s.rate;
  P(1, 1) = P(2, 2) = 1.0;
  out.gradient = P.transpose() * grad;
  if (order == 2) {
    out.hessian = P.transpose() * hess * P;
    out.hessian(3, 3) += grad[0] * s.acceleration;
  }
  return out;
}

void Transcription::TakeSway(const model::Scenario& s) {
  sway_ = s.planned_sway.has_value();
  sway_path_ = model::PlannedSwayPath(s, 0.0, 0.0);  // noise-free: no allocation
}

Transcription::SwayValue Transcription::Sway(double t) const {
  if (!sway_) return {};
  return {sway_path_.SpiralAngle(t), sway_path_.SpiralRate(t), sway_path_.SpiralAcceleration(t)};
}

void Transcription::FillNodeTimes(Eigen::VectorXd& z) const {
  if (!sway_ || z.size() != num_variables()) return;  // (an empty start: nothing to fill)
  for (int j = 0; j < nodes(); ++j)
    z[TimeIndex(j)] = NodeTime(z, j);
}

Transcription::LagWeights Transcription::Lag(double h) const {
  // s = h/τ, φ = e^(−s), q = (1 − e^(−s))/s: γ_a = q − φ, γ_b = 1 − q (the hold's weights on the
  // interval's end fields). Below s = 0.01 q and its derivatives by their series (the closed
  // forms cancel there); the truncation is below s⁶/5040 < 1e-15.
  const double tau = lag_, x = h / tau, e = std::exp(-x);
  double q, dq, ddq;  // q(s), q'(s), q''(s)
  if (x < 1e-2) {
    q = 1.0 - x / 2.0 + x * x / 6.0 - x * x * x / 24.0 + x * x * x * x / 120.0 -
        x * x * x * x * x / 720.0;
    dq = -0.5 + x / 3.0 - x * x / 8.0 + x * x * x / 30.0 - x * x * x * x / 144.0;
    ddq = 1.0 / 3.0 - x / 4.0 + x * x / 10.0 - x * x * x / 36.0;
  } else {
    const double n = -std::expm1(-x);
    q = n / x;
    dq = e / x - n / (x * x);
    ddq = -e / x - 2.0 * e / (x * x) + 2.0 * n / (x * x * x);
  }
  LagWeights w;
  w.phi = e;
  w.ga = q - e;
  w.gb = 1.0 - q;
  w.dphi = -e / tau;
  w.dga = (dq + e) / tau;
  w.dgb = -dq / tau;
  w.ddphi = e / (tau * tau);
  w.ddga = (ddq - e) / (tau * tau);
  w.ddgb = -ddq / (tau * tau);
  return w;
}

void Transcription::FillAppliedField(Eigen::VectorXd& z) const {
  if (!lagged() || z.size() != num_variables()) return;
  const double e_max = (1.0 - kBackOff) * scenario_.field.max_magnitude / kVoltsPerMetrePerUnit;
  for (int j = 0; j < nodes(); ++j) {
    if (z[AppliedIndex(j, 0)] != 0.0 || z[AppliedIndex(j, 1)] != 0.0) continue;  // it has one
    const int a = std::max(j - 1, 0), b = std::min(j + 1, nodes() - 1);
    const double dt = NodeTime(z, b) - NodeTime(z, a);
    Eigen::Vector2d e(z[Index(j, 3)], z[Index(j, 4)]);
    if (dt > 0.0) {
      e += lag_ *
           Eigen::Vector2d(z[Index(b, 3)] - z[Index(a, 3)], z[Index(b, 4)] - z[Index(a, 4)]) / dt;
    }
    if (e.norm() > e_max) e *= e_max / e.norm();
    z[AppliedIndex(j, 0)] = e.x();
    z[AppliedIndex(j, 1)] = e.y();
  }
  if (scenario_.start_field) {
    z[AppliedIndex(0, 0)] = scenario_.start_field->x() / kVoltsPerMetrePerUnit;
    z[AppliedIndex(0, 1)] = scenario_.start_field->y() / kVoltsPerMetrePerUnit;
  }
}

void Transcription::RouteBounds() {
  const double shrink = 1.0 - options_.waypoint_margin;
  for (std::size_t i = 0; i < rows_.size(); ++i) {
    const Row& row = rows_[i];
    const auto index = static_cast<Eigen::Index>(i);
    if (row.kind == Kind::kWaypoint) {
      const double r =
          shrink * scenario_.waypoints[static_cast<std::size_t>(row.a)].radius / kMetresPerUnit;
      upper_[index] = r * r;
    } else if (row.kind == Kind::kHeading) {
      lower_[index] =
          std::cos(shrink * scenario_.waypoints[static_cast<std::size_t>(row.a)].heading_tolerance);
    } else if (row.kind == Kind::kDuration) {
      upper_[index] = *scenario_.max_duration;
    } else if (row.kind == Kind::kTurnRate) {
      lower_[index] = -scenario_.turn_rate_fraction;
      upper_[index] = scenario_.turn_rate_fraction;
    }
  }
}

void Transcription::AddRow(Kind kind, int a, int b, double lower, double upper) {
  rows_.push_back({kind, a, b});
  lower_.conservativeResize(lower_.size() + 1);
  upper_.conservativeResize(upper_.size() + 1);
  lower_[lower_.size() - 1] = lower;
  upper_[upper_.size() - 1] = upper;
}

namespace {

// The nonlinear part D of interval i's defect (the defect is x_b − x_a + D) for any scalar.
// Written component by component: Eigen's matrix expressions do not mix nested AutoDiff
// scalars with doubles.
// With a planned sway (`sway` non-null) the rates are those of the swayed axis ψ = φ + φ̄(t)
// (Sec. 3.5) at the node times w[7], w[8] and, for Hermite–Simpson, at the midpoint's
// (t_a + t_b)/2; φ itself, the mean axis, is the state.
template <typename T>
std::array<T, 3> DefectPart(const model::OverdampedDynamics& dyn, bool hermite_simpson,
                            double divisor, const T* w, const SpiralAngle* sway) {
  auto f = [&](const T& phi, const T& ex, const T& ey) {
    const Eigen::Matrix<T, 3, 1> r =
        dyn.RatesT<T>(phi, T(kVoltsPerMetrePerUnit * ex), T(kVoltsPerMetrePerUnit * ey));
    return std::array<T, 3>{T(r[0] / kMetresPerUnit), T(r[1] / kMetresPerUnit), r[2]};
  };
  const T h = w[6] / divisor;
  const std::array<T, 3> fa = f(sway ? T(w[0] + (*sway)(w[7])) : w[0], w[1], w[2]);
  const std::array<T, 3> fb = f(sway ? T(w[3] + (*sway)(w[8])) : w[3], w[4], w[5]);
  std::array<T, 3> out;
  if (!hermite_simpson) {
    for (int c = 0; c < 3; ++c)
      out[c] = -(h / 2.0) * (fa[c] + fb[c]);
    return out;
  }
  // Only φ_m enters f at the midpoint (f does not depend on X, Y).
  T phi_m = 0.5 * (w[0] + w[3]) + (h / 8.0) * (fa[2] - fb[2]);
  if (sway) phi_m += (*sway)(T(0.5 * (w[7] + w[8])));
  const std::array<T, 3> fm = f(phi_m, T(0.5 * (w[1] + w[4])), T(0.5 * (w[2] + w[5])));
  for (int c = 0; c < 3; ++c)
    out[c] = -(h / 6.0) * (fa[c] + 4.0 * fm[c] + fb[c]);
  return out;
}

}  // namespace

namespace {

// f (scaled rates) at v = (φ, ex, ey) with its Jacobian and the Hessian of each component,
// by nested forward-mode AD over the three variables.
struct LocalRates {
  Eigen::Vector3d f;
  Eigen::Matrix3d jacobian;    // (component, variable)
  Eigen::Matrix3d hessian[3];  // per component
};

LocalRates Local(const model::OverdampedDynamics& dyn, double phi, double ex, double ey) {
  using J1 = Eigen::AutoDiffScalar<Eigen::Vector3d>;
  using J2 = Eigen::AutoDiffScalar<Eigen::Matrix<J1, 3, 1>>;
  J2 v[3];
  const double x[3] = {phi, ex, ey};
  for (int k = 0; k < 3; ++k) {
    v[k].value() = J1(x[k], 3, k);
    v[k].derivatives() = Eigen::Matrix<J1, 3, 1>::Constant(J1(0.0));
    v[k].derivatives()[k] = J1(1.0);
  }
  const Eigen::Matrix<J2, 3, 1> r =
      dyn.RatesT<J2>(v[0], J2(kVoltsPerMetrePerUnit * v[1]), J2(kVoltsPerMetrePerUnit * v[2]));
  LocalRates out;
  const double scale[3] = {1.0 / kMetresPerUnit, 1.0 / kMetresPerUnit, 1.0};
  for (int c = 0; c < 3; ++c) {
    out.f[c] = scale[c] * r[c].value().value();
    for (int a = 0; a < 3; ++a) {
      out.jacobian(c, a) = scale[c] * r[c].derivatives()[a].value();
      for (int b = 0; b < 3; ++b)
        out.hessian[c](a, b) = scale[c] * r[c].derivatives()[a].derivatives()[b];
    }
  }
  return out;
}

}  // namespace

// ∇²(Σ_c λ_c D_c) over w = (φ_a, ex_a, ey_a, φ_b, ex_b, ey_b, T, t_a, t_b), by the chain rule
// from the second derivatives of f at the interval's points (three variables each: the swayed
// axis ψ and the field). D = −(T/(κn)) S with h = T/n (n = N on a uniform leg, 1/fraction
// otherwise), S = f_a + f_b (trapezoidal, κ = 2) or f_a + 4 f_m + f_b (Hermite–Simpson, κ = 6).
// At an end point ψ = φ + φ̄(t) (∂ψ/∂t = φ̄', ∂²ψ/∂t² = φ̄''); at the midpoint
// ψ_m = (φ_a + φ_b)/2 + (T/8n)(f_φ(a) − f_φ(b)) + φ̄((t_a + t_b)/2), u_m = (u_a + u_b)/2.
// Without a planned sway φ̄ ≡ 0 and the node-time columns vanish.
Eigen::Matrix<double, 9, 9> Transcription::DefectHessian(bool hermite_simpson, double divisor,
                                                         const double* w,
                                                         const Eigen::Vector3d& lambda) const {
  using Mat9 = Eigen::Matrix<double, 9, 9>;
  using Row9 = Eigen::Matrix<double, 1, 9>;
  using Map = Eigen::Matrix<double, 3, 9>;  // ∂(ψ, ex, ey)/∂w at a point
  const double n = divisor, T = w[6];
  const SwayValue sa = sway_ ? Sway(w[7]) : SwayValue{};
  const SwayValue sb = sway_ ? Sway(w[8]) : SwayValue{};
  const LocalRates a = Local(dynamics_, w[0] + sa.angle, w[1], w[2]);
  const LocalRates b = Local(dynamics_, w[3] + sb.angle, w[4], w[5]);
  Map Pa = Map::Zero(), Pb = Map::Zero();
  Pa(0, 0) = 1.0;
  Pa(0, 7) = sa.rate;
  Pa(1, 1) = Pa(2, 2) = 1.0;
  Pb(0, 3) = 1.0;
  Pb(0, 8) = sb.rate;
  Pb(1, 4) = Pb(2, 5) = 1.0;
  // Gradient and Hessian of component c of f at an end point (time column `tc`).
  const auto grad = [](const LocalRates& L, const Map& P, int c) -> Row9 {
    return L.jacobian.row(c) * P;
  };
  const auto hess = [](const LocalRates& L, const Map& P, int c, int tc, double acc) -> Mat9 {
    Mat9 H = P.transpose() * L.hessian[c] * P;
    H(tc, tc) += L.jacobian(c, 0) * acc;
    return H;
  };
  const double kappa = hermite_simpson ? 6.0 : 2.0;
  Mat9 out = Mat9::Zero();
  // Midpoint quantities (Hermite–Simpson only).
  LocalRates m{};
  Map Pm = Map::Zero();
  Mat9 Hpsi_m = Mat9::Zero();
  if (hermite_simpson) {
    const double c8 = T / (8.0 * n);
    const double phi_m = 0.5 * (w[0] + w[3]) + c8 * (a.f[2] - b.f[2]);
    const SwayValue sm = sway_ ? Sway(0.5 * (w[7] + w[8])) : SwayValue{};
    m = Local(dynamics_, phi_m + sm.angle, 0.5 * (w[1] + w[4]), 0.5 * (w[2] + w[5]));
    const Row9 ga = grad(a, Pa, 2), gb = grad(b, Pb, 2);
    Pm.row(0) = c8 * (ga - gb);
    Pm(0, 0) += 0.5;
    Pm(0, 3) += 0.5;
    Pm(0, 6) += (a.f[2] - b.f[2]) / (8.0 * n);
    Pm(0, 7) += 0.5 * sm.rate;
    Pm(0, 8) += 0.5 * sm.rate;
    Pm(1, 1) = Pm(1, 4) = 0.5;
    Pm(2, 2) = Pm(2, 5) = 0.5;
    Hpsi_m = c8 * (hess(a, Pa, 2, 7, sa.acceleration) - hess(b, Pb, 2, 8, sb.acceleration));
    for (int k = 0; k < 9; ++k) {
      Hpsi_m(6, k) += (ga[k] - gb[k]) / (8.0 * n);
      Hpsi_m(k, 6) += (ga[k] - gb[k]) / (8.0 * n);
    }
    for (int r : {7, 8}) {
      for (int c : {7, 8})
        Hpsi_m(r, c) += 0.25 * sm.acceleration;
    }
  }
  for (int c = 0; c < 3; ++c) {
    if (lambda[c] == 0.0) continue;
    Row9 grad_s = grad(a, Pa, c) + grad(b, Pb, c);
    Mat9 hess_s = hess(a, Pa, c, 7, sa.acceleration) + hess(b, Pb, c, 8, sb.acceleration);
    if (hermite_simpson) {
      grad_s += 4.0 * m.jacobian.row(c) * Pm;
      hess_s += 4.0 * (Pm.transpose() * m.hessian[c] * Pm + m.jacobian(c, 0) * Hpsi_m);
    }
    Mat9 hess_d = -(T / (kappa * n)) * hess_s;
    for (int k = 0; k < 9; ++k) {
      hess_d(6, k) -= grad_s[k] / (kappa * n);
      hess_d(k, 6) -= grad_s[k] / (kappa * n);
    }
    out += lambda[c] * hess_d;
  }
  return out;
}

void Transcription::VariableBounds(Eigen::VectorXd& lower, Eigen::VectorXd& upper) const {
  lower.setConstant(num_variables(), -kInfinity);
  upper.setConstant(num_variables(), kInfinity);
  const double e_max = (1.0 - kBackOff) * scenario_.field.max_magnitude / kVoltsPerMetrePerUnit;
  double x_lo = -1e3, x_hi = 1e3, y_lo = -1e3, y_hi = 1e3;  // mm: the scenario's absurd bound
  if (scenario_.chamber) {
    const double m = options_.chamber_margin;
    x_lo = (scenario_.chamber->x_min + m) / kMetresPerUnit;
    x_hi = (scenario_.chamber->x_max - m) / kMetresPerUnit;
    y_lo = (scenario_.chamber->y_min + m) / kMetresPerUnit;
    y_hi = (scenario_.chamber->y_max - m) / kMetresPerUnit;
  }
  for (int j = 0; j < nodes(); ++j) {
    lower[Index(j, 0)] = x_lo;
    upper[Index(j, 0)] = x_hi;
    lower[Index(j, 1)] = y_lo;
    upper[Index(j, 1)] = y_hi;
    for (int c : {3, 4}) {
      lower[Index(j, c)] = -e_max;
      upper[Index(j, c)] = e_max;
    }
  }
  const double start[3] = {scenario_.start.x / kMetresPerUnit, scenario_.start.y / kMetresPerUnit,
                           scenario_.start.heading};
  for (int c = 0; c < 3; ++c)
    lower[Index(0, c)] = upper[Index(0, c)] = start[c];
  if (lagged()) {
    for (int j = 0; j < nodes(); ++j) {
      for (int c : {0, 1}) {
        lower[AppliedIndex(j, c)] = -e_max;
        upper[AppliedIndex(j, c)] = e_max;
      }
    }
    // The cell starts acting on the start's acting field (the lag's state).
    const Eigen::Vector2d acting = scenario_.StartActingField() / kVoltsPerMetrePerUnit;
    lower[Index(0, 3)] = upper[Index(0, 3)] = acting.x();
    lower[Index(0, 4)] = upper[Index(0, 4)] = acting.y();
  }
  if (scenario_.start_field) {  // a schedule that continues another starts with its field
    lower[FieldIndex(0, 0)] = upper[FieldIndex(0, 0)] =
        scenario_.start_field->x() / kVoltsPerMetrePerUnit;
    lower[FieldIndex(0, 1)] = upper[FieldIndex(0, 1)] =
        scenario_.start_field->y() / kVoltsPerMetrePerUnit;
  }
  for (int k = 0; k < legs_; ++k) {
    lower[DurationIndex(k)] = 1e-3;
    upper[DurationIndex(k)] = scenario_.max_duration.value_or(1e3);
  }
  if (sway_) lower[TimeIndex(0)] = upper[TimeIndex(0)] = 0.0;  // the planned sway's t = 0
}

Transcription::MidpointClearance Transcription::Midpoint(const Eigen::VectorXd& z, int interval,
                                                         int obstacle) const {
  const model::Obstacle& o = scenario_.obstacles[static_cast<std::size_t>(obstacle)];
  const Eigen::Vector2d a(z[Index(interval, 0)], z[Index(interval, 1)]);
  const Eigen::Vector2d b(z[Index(interval + 1, 0)], z[Index(interval + 1, 1)]);
  MidpointClearance m;
  m.d = 0.5 * (a + b) - o.centre / kMetresPerUnit;
  m.u = b - a;
  m.q = (o.radius + options_.obstacle_margin) / kMetresPerUnit +
        sagitta_coefficient_ * m.u.squaredNorm();
  return m;
}

double Transcription::NodePosition(int leg, int node) const {
  const int first = LegFirstNode(leg);
  if (uniform_n_[static_cast<std::size_t>(leg)] > 0) {
    return static_cast<double>(node - first) / uniform_n_[static_cast<std::size_t>(leg)];
  }
  return node == first ? 0.0 : node_position_[static_cast<std::size_t>(node)];
}

std::array<int, 9> Transcription::DefectColumns(int i) const {
  return {Index(i, 2),
          Index(i, 3),
          Index(i, 4),
          Index(i + 1, 2),
          Index(i + 1, 3),
          Index(i + 1, 4),
          DurationIndex(leg_of_interval_[static_cast<std::size_t>(i)]),
          sway_ ? TimeIndex(i) : -1,
          sway_ ? TimeIndex(i + 1) : -1};
}

int Transcription::MaxIntervalsPerLeg() const {
  std::size_t most = 0;
  for (const auto& f : leg_fractions_)
    most = std::max(most, f.size());
  return static_cast<int>(most);
}

double Transcription::NodeTime(const Eigen::VectorXd& z, int node) const {
  double t = 0.0;
  for (int k = 0; k < legs_ && node > LegFirstNode(k); ++k) {
    const int last = std::min(node, LegEndNode(k));
    if (uniform_n_[k] > 0) {
      t += z[DurationIndex(k)] * (last - LegFirstNode(k)) / uniform_n_[k];
    } else {
      for (int i = LegFirstNode(k); i < last; ++i)
        t += z[DurationIndex(k)] / divisor_[i];
    }
  }
  return t;
}

double Transcription::Objective(const Eigen::VectorXd& z) const {
  double value = 0.0;
  const bool energy = scenario_.objective == model::Objective::kMinEnergy;
  const auto E = [&](int node, int c) { return z[FieldIndex(node, c)]; };
  for (int i = 0; i < intervals(); ++i) {
    const double dx = E(i + 1, 0) - E(i, 0), dy = E(i + 1, 1) - E(i, 1);
    value += options_.rate_penalty * (dx * dx + dy * dy);
    if (energy) {
      const double h = z[DurationIndex(leg_of_interval_[i])] / divisor_[i];
      const double ea = E(i, 0) * E(i, 0) + E(i, 1) * E(i, 1);
      const double eb = E(i + 1, 0) * E(i + 1, 0) + E(i + 1, 1) * E(i + 1, 1);
      value += 0.5 * h * (ea + eb);
    }
  }
  if (!energy) {
    for (int k = 0; k < legs_; ++k)
      value += z[DurationIndex(k)];
  }
  return value;
}

void Transcription::ObjectiveGradient(const Eigen::VectorXd& z, Eigen::VectorXd& grad) const {
  grad.setZero(num_variables());
  const bool energy = scenario_.objective == model::Objective::kMinEnergy;
  for (int i = 0; i < intervals(); ++i) {
    for (int c : {0, 1}) {
      const double d = z[FieldIndex(i + 1, c)] - z[FieldIndex(i, c)];
      grad[FieldIndex(i + 1, c)] += 2.0 * options_.rate_penalty * d;
      grad[FieldIndex(i, c)] -= 2.0 * options_.rate_penalty * d;
    }
    if (energy) {
      const int t = DurationIndex(leg_of_interval_[i]);
      const double h = z[t] / divisor_[i];
      double sum = 0.0;
      for (int node : {i, i + 1}) {
        for (int c : {0, 1}) {
          grad[FieldIndex(node, c)] += h * z[FieldIndex(node, c)];
          sum += z[FieldIndex(node, c)] * z[FieldIndex(node, c)];
        }
      }
      grad[t] += 0.5 * sum / divisor_[i];
    }
  }
  if (!energy) {
    for (int k = 0; k < legs_; ++k)
      grad[DurationIndex(k)] += 1.0;
  }
}

void Transcription::Constraints(const Eigen::VectorXd& z, Eigen::VectorXd& g) const {
  g.resize(num_constraints());
  const bool hs = options_.scheme == CollocationSolver::Options::Scheme::kHermiteSimpson;
  Eigen::Vector3d defect = Eigen::Vector3d::Zero();
  int defect_interval = -1;
  for (int r = 0; r < num_constraints(); ++r) {
    const Row& row = rows_[static_cast<std::size_t>(r)];
    switch (row.kind) {
      case Kind::kDefect: {
        const int i = row.a;
        if (i != defect_interval) {
          const std::array<int, kNonlinear> cols = DefectColumns(i);
          double w[kNonlinear] = {};
          for (int v = 0; v < kNonlinear; ++v)
            w[v] = cols[v] >= 0 ? z[cols[v]] : 0.0;
          const SpiralAngle sway{&sway_path_};
          const std::array<double, 3> d =
              DefectPart<double>(dynamics_, hs, divisor_[i], w, sway_ ? &sway : nullptr);
          for (int c = 0; c < 3; ++c)
            defect[c] = d[c] + z[Index(i + 1, c)] - z[Index(i, c)];
          defect_interval = i;
        }
        g[r] = defect[row.b];
        break;
      }
      case Kind::kMagnitude:
        g[r] = z[FieldIndex(row.a, 0)] * z[FieldIndex(row.a, 0)] +
               z[FieldIndex(row.a, 1)] * z[FieldIndex(row.a, 1)];
        break;
      case Kind::kMidMagnitude: {
        const int i = row.a;
        g[r] = z[FieldIndex(i, 0)] * z[FieldIndex(i + 1, 0)] +
               z[FieldIndex(i, 1)] * z[FieldIndex(i + 1, 1)];
        break;
      }
      case Kind::kRate: {
        const int i = row.a;
        const double dx = z[FieldIndex(i + 1, 0)] - z[FieldIndex(i, 0)];
        const double dy = z[FieldIndex(i + 1, 1)] - z[FieldIndex(i, 1)];
        const double h = z[DurationIndex(leg_of_interval_[i])] / divisor_[i];
        g[r] = dx * dx + dy * dy - rate_limit_ * rate_limit_ * h * h;
        break;
      }
      case Kind::kWaypoint: {
        const model::Waypoint& w = scenario_.waypoints[static_cast<std::size_t>(row.a)];
        const double dx = z[Index(row.b, 0)] - w.position.x() / kMetresPerUnit;
        const double dy = z[Index(row.b, 1)] - w.position.y() / kMetresPerUnit;
        g[r] = dx * dx + dy * dy;
        break;
      }
      case Kind::kHeading:
        g[r] = std::cos(z[Index(row.b, 2)] -
                        *scenario_.waypoints[static_cast<std::size_t>(row.a)].heading);
        break;
      case Kind::kObstacle: {
        const Eigen::Vector2d c =
            scenario_.obstacles[static_cast<std::size_t>(row.a)].centre / kMetresPerUnit;
        if (row.b >= 0) {
          const double x = z[Index(row.b, 0)], y = z[Index(row.b, 1)];
          g[r] = (x - c.x()) * (x - c.x()) + (y - c.y()) * (y - c.y());
        } else {
          const MidpointClearance m = Midpoint(z, -row.b - 1, row.a);
          g[r] = m.d.squaredNorm() - m.q * m.q;
        }
        break;
      }
      case Kind::kDuration: {
        double sum = 0.0;
        for (int k = 0; k < legs_; ++k)
          sum += z[DurationIndex(k)];
        g[r] = sum;
        break;
      }
      case Kind::kNodeTime: {
        const int i = row.a;
        g[r] = z[TimeIndex(i + 1)] - z[TimeIndex(i)] -
               z[DurationIndex(leg_of_interval_[static_cast<std::size_t>(i)])] / divisor_[i];
        break;
      }
      case Kind::kTurnRate:
        g[r] = TurnRate(z, row.a, 0).g;
        break;
      case Kind::kLag: {
        const int i = row.a, c = row.b;
        const LagWeights w = Lag(z[DurationIndex(leg_of_interval_[i])] / divisor_[i]);
        g[r] = z[Index(i + 1, 3 + c)] - w.phi * z[Index(i, 3 + c)] - w.ga * z[AppliedIndex(i, c)] -
               w.gb * z[AppliedIndex(i + 1, c)];
        break;
      }
    }
  }
}

void Transcription::JacobianValues(const Eigen::VectorXd& z, Eigen::VectorXd& values) const {
  values.setZero(static_cast<Eigen::Index>(JacobianStructure().size()));
  jacobian_.Begin(values.data());
  EmitJacobian(z);
}

template <int N>
void Transcription::DefectJacobian(const Eigen::VectorXd& z, int interval,
                                   const std::array<int, 9>& cols, bool hermite_simpson,
                                   Eigen::Matrix<double, 3, 9>& dD) const {
  using Jet = JetN<N>;
  Jet w[kNonlinear];
  for (int v = 0; v < N; ++v)
    w[v] = Jet(z[cols[v]], N, v);
  const SpiralAngle sway{&sway_path_};
  const auto D = DefectPart<Jet>(dynamics_, hermite_simpson, divisor_[interval], w,
                                 N == kNonlinear ? &sway : nullptr);
  dD.setZero();
  for (int c = 0; c < 3; ++c)
    dD.row(c).head<N>() = D[c].derivatives().transpose();
}

void Transcription::EmitJacobian(const Eigen::VectorXd& z) const {
  const bool hs = options_.scheme == CollocationSolver::Options::Scheme::kHermiteSimpson;
  Eigen::Matrix<double, 3, kNonlinear> dD = Eigen::Matrix<double, 3, kNonlinear>::Zero();
  int defect_interval = -1;
  for (int r = 0; r < num_constraints(); ++r) {
    const Row& row = rows_[static_cast<std::size_t>(r)];
    auto& J = jacobian_;
    switch (row.kind) {
      case Kind::kDefect: {
        const int i = row.a;
        const std::array<int, kNonlinear> cols = DefectColumns(i);
        if (i != defect_interval) {
          if (sway_) {
            DefectJacobian<kNonlinear>(z, i, cols, hs, dD);
          } else {
            DefectJacobian<kUntimed>(z, i, cols, hs, dD);
          }
          defect_interval = i;
        }
        const int c = row.b;
        if (c < 2) {
          J.Add(r, Index(i, c), -1.0);
          J.Add(r, Index(i + 1, c), 1.0);
        }
        for (int v = 0; v < kNonlinear; ++v) {
          if (cols[v] < 0) continue;
          double value = dD(c, v);
          if (c == 2 && v == 0) value -= 1.0;  // −φ_a
          if (c == 2 && v == 3) value += 1.0;  // +φ_b
          J.Add(r, cols[v], value);
        }
        break;
      }
      case Kind::kMagnitude:
        J.Add(r, FieldIndex(row.a, 0), 2.0 * z[FieldIndex(row.a, 0)]);
        J.Add(r, FieldIndex(row.a, 1), 2.0 * z[FieldIndex(row.a, 1)]);
        break;
      case Kind::kMidMagnitude: {
        const int i = row.a;
        for (int c : {0, 1}) {
          J.Add(r, FieldIndex(i, c), z[FieldIndex(i + 1, c)]);
          J.Add(r, FieldIndex(i + 1, c), z[FieldIndex(i, c)]);
        }
        break;
      }
      case Kind::kRate: {
        const int i = row.a;
        for (int c : {0, 1}) {
          const double d = z[FieldIndex(i + 1, c)] - z[FieldIndex(i, c)];
          J.Add(r, FieldIndex(i, c), -2.0 * d);
          J.Add(r, FieldIndex(i + 1, c), 2.0 * d);
        }
        const int t = DurationIndex(leg_of_interval_[i]);
        J.Add(r, t, -2.0 * rate_limit_ * rate_limit_ * z[t] / (divisor_[i] * divisor_[i]));
        break;
      }
      case Kind::kWaypoint: {
        const model::Waypoint& w = scenario_.waypoints[static_cast<std::size_t>(row.a)];
        J.Add(r, Index(row.b, 0), 2.0 * (z[Index(row.b, 0)] - w.position.x() / kMetresPerUnit));
        J.Add(r, Index(row.b, 1), 2.0 * (z[Index(row.b, 1)] - w.position.y() / kMetresPerUnit));
        break;
      }
      case Kind::kHeading:
        J.Add(r, Index(row.b, 2),
              -std::sin(z[Index(row.b, 2)] -
                        *scenario_.waypoints[static_cast<std::size_t>(row.a)].heading));
        break;
      case Kind::kObstacle: {
        const Eigen::Vector2d c =
            scenario_.obstacles[static_cast<std::size_t>(row.a)].centre / kMetresPerUnit;
        if (row.b >= 0) {
          J.Add(r, Index(row.b, 0), 2.0 * (z[Index(row.b, 0)] - c.x()));
          J.Add(r, Index(row.b, 1), 2.0 * (z[Index(row.b, 1)] - c.y()));
        } else {
          // g = |m − c|² − q², q = ρ + κ|u|², m = (p_i + p_{i+1})/2, u = p_{i+1} − p_i:
          // ∂g/∂p_i = d + 4κq u, ∂g/∂p_{i+1} = d − 4κq u.
          const int i = -row.b - 1;
          const MidpointClearance m = Midpoint(z, i, row.a);
          const Eigen::Vector2d ga = m.d + 4.0 * sagitta_coefficient_ * m.q * m.u;
          const Eigen::Vector2d gb = m.d - 4.0 * sagitta_coefficient_ * m.q * m.u;
          for (int c2 : {0, 1}) {
            J.Add(r, Index(i, c2), ga[c2]);
            J.Add(r, Index(i + 1, c2), gb[c2]);
          }
        }
        break;
      }
      case Kind::kDuration:
        for (int k = 0; k < legs_; ++k)
          J.Add(r, DurationIndex(k), 1.0);
        break;
      case Kind::kNodeTime: {
        const int i = row.a;
        J.Add(r, TimeIndex(i + 1), 1.0);
        J.Add(r, TimeIndex(i), -1.0);
        J.Add(r, DurationIndex(leg_of_interval_[static_cast<std::size_t>(i)]), -1.0 / divisor_[i]);
        break;
      }
      case Kind::kTurnRate: {
        const TurnRateValue t = TurnRate(z, row.a, 1);
        for (int c = 0; c < 3; ++c)
          J.Add(r, Index(row.a, c + 2), t.gradient[c]);
        if (sway_) J.Add(r, TimeIndex(row.a), t.gradient[3]);
        break;
      }
      case Kind::kLag: {
        const int i = row.a, c = row.b;
        const int t = DurationIndex(leg_of_interval_[i]);
        const double n = divisor_[i];
        const LagWeights w = Lag(z[t] / n);
        J.Add(r, Index(i + 1, 3 + c), 1.0);
        J.Add(r, Index(i, 3 + c), -w.phi);
        J.Add(r, AppliedIndex(i, c), -w.ga);
        J.Add(r, AppliedIndex(i + 1, c), -w.gb);
        J.Add(r, t,
              -(w.dphi * z[Index(i, 3 + c)] + w.dga * z[AppliedIndex(i, c)] +
                w.dgb * z[AppliedIndex(i + 1, c)]) /
                  n);
        break;
      }
    }
  }
}

void Transcription::HessianValues(const Eigen::VectorXd& z, double sigma,
                                  const Eigen::VectorXd& lambda, Eigen::VectorXd& values) const {
  values.setZero(static_cast<Eigen::Index>(HessianStructure().size()));
  hessian_.Begin(values.data());
  EmitHessian(z, sigma, lambda);
}

void Transcription::EmitHessian(const Eigen::VectorXd& z, double sigma,
                                const Eigen::VectorXd& lambda) const {
  auto& H = hessian_;
  const bool hs = options_.scheme == CollocationSolver::Options::Scheme::kHermiteSimpson;
  const bool energy = scenario_.objective == model::Objective::kMinEnergy;
  // Objective: the rate penalty and, for min_energy, ∫|E|².
  for (int i = 0; i < intervals(); ++i) {
    const double p = 2.0 * sigma * options_.rate_penalty;
    for (int c : {0, 1}) {
      H.Add(FieldIndex(i, c), FieldIndex(i, c), p, true);
      H.Add(FieldIndex(i + 1, c), FieldIndex(i + 1, c), p, true);
      H.Add(FieldIndex(i + 1, c), FieldIndex(i, c), -p, true);
    }
    if (energy) {
      const int t = DurationIndex(leg_of_interval_[i]);
      for (int node : {i, i + 1}) {
        for (int c : {0, 1}) {
          H.Add(FieldIndex(node, c), FieldIndex(node, c), sigma * z[t] / divisor_[i], true);
          H.Add(t, FieldIndex(node, c), sigma * z[FieldIndex(node, c)] / divisor_[i], true);
        }
      }
    }
  }
  for (int r = 0; r < num_constraints(); ++r) {
    const Row& row = rows_[static_cast<std::size_t>(r)];
    const double l = lambda[r];
    switch (row.kind) {
      case Kind::kDefect: {
        if (row.b != 0) break;  // one pass per interval, for its three rows together
        const int i = row.a;
        const std::array<int, kNonlinear> cols = DefectColumns(i);
        double w[kNonlinear] = {};
        for (int v = 0; v < kNonlinear; ++v)
          w[v] = cols[v] >= 0 ? z[cols[v]] : 0.0;
        const Eigen::Matrix<double, kNonlinear, kNonlinear> M = DefectHessian(
            hs, divisor_[i], w, Eigen::Vector3d(lambda[r], lambda[r + 1], lambda[r + 2]));
        for (int a = 0; a < kNonlinear; ++a) {
          if (cols[a] < 0) continue;
          for (int b = 0; b <= a; ++b) {
            if (cols[b] >= 0) H.Add(cols[a], cols[b], M(a, b), true);
          }
        }
        break;
      }
      case Kind::kMagnitude:
        H.Add(FieldIndex(row.a, 0), FieldIndex(row.a, 0), 2.0 * l, true);
        H.Add(FieldIndex(row.a, 1), FieldIndex(row.a, 1), 2.0 * l, true);
        break;
      case Kind::kMidMagnitude: {
        const int i = row.a;
        for (int c : {0, 1})
          H.Add(FieldIndex(i + 1, c), FieldIndex(i, c), l, true);
        break;
      }
      case Kind::kRate: {
        const int i = row.a;
        for (int c : {0, 1}) {
          H.Add(FieldIndex(i, c), FieldIndex(i, c), 2.0 * l, true);
          H.Add(FieldIndex(i + 1, c), FieldIndex(i + 1, c), 2.0 * l, true);
          H.Add(FieldIndex(i + 1, c), FieldIndex(i, c), -2.0 * l, true);
        }
        const int t = DurationIndex(leg_of_interval_[i]);
        H.Add(t, t, -2.0 * l * rate_limit_ * rate_limit_ / (divisor_[i] * divisor_[i]), true);
        break;
      }
      case Kind::kWaypoint:
        H.Add(Index(row.b, 0), Index(row.b, 0), 2.0 * l, true);
        H.Add(Index(row.b, 1), Index(row.b, 1), 2.0 * l, true);
        break;
      case Kind::kHeading:
        H.Add(Index(row.b, 2), Index(row.b, 2),
              -l * std::cos(z[Index(row.b, 2)] -
                            *scenario_.waypoints[static_cast<std::size_t>(row.a)].heading),
              true);
        break;
      case Kind::kObstacle:
        if (row.b >= 0) {
          H.Add(Index(row.b, 0), Index(row.b, 0), 2.0 * l, true);
          H.Add(Index(row.b, 1), Index(row.b, 1), 2.0 * l, true);
        } else {
          // With M = ∇²_u(−q²) = −4κq I − 8κ² u uᵀ: H_aa = H_bb = I/2 + M, H_ba = I/2 − M.
          const int i = -row.b - 1;
          const MidpointClearance m = Midpoint(z, i, row.a);
          const double k = sagitta_coefficient_;
          const Eigen::Matrix2d M =
              -4.0 * k * m.q * Eigen::Matrix2d::Identity() - 8.0 * k * k * m.u * m.u.transpose();
          for (int a = 0; a < 2; ++a) {
            for (int b = 0; b < 2; ++b) {
              const double half = a == b ? 0.5 : 0.0;
              if (b <= a) {
                H.Add(Index(i, a), Index(i, b), l * (half + M(a, b)), true);
                H.Add(Index(i + 1, a), Index(i + 1, b), l * (half + M(a, b)), true);
              }
              H.Add(Index(i + 1, a), Index(i, b), l * (half - M(a, b)), true);
            }
          }
        }
        break;
      case Kind::kDuration:
      case Kind::kNodeTime:  // linear
        break;
      case Kind::kTurnRate: {
        const TurnRateValue t = TurnRate(z, row.a, 2);
        const int cols[4] = {Index(row.a, 2), Index(row.a, 3), Index(row.a, 4),
                             sway_ ? TimeIndex(row.a) : -1};
        for (int a = 0; a < 4; ++a) {
          if (cols[a] < 0) continue;
          for (int b = 0; b <= a; ++b) {
            if (cols[b] >= 0) H.Add(cols[a], cols[b], l * t.hessian(a, b), true);
          }
        }
        break;
      }
      case Kind::kLag: {
        // g is linear in the fields and smooth in h = T/n: ∂²g/∂T² and ∂²g/∂T∂(E_c,a, A_a, A_b).
        const int i = row.a, c = row.b;
        const int t = DurationIndex(leg_of_interval_[i]);
        const double n = divisor_[i];
        const LagWeights w = Lag(z[t] / n);
        H.Add(t, t,
              -l *
                  (w.ddphi * z[Index(i, 3 + c)] + w.ddga * z[AppliedIndex(i, c)] +
                   w.ddgb * z[AppliedIndex(i + 1, c)]) /
                  (n * n),
              true);
        H.Add(t, Index(i, 3 + c), -l * w.dphi / n, true);
        H.Add(t, AppliedIndex(i, c), -l * w.dga / n, true);
        H.Add(t, AppliedIndex(i + 1, c), -l * w.dgb / n, true);
        break;
      }
    }
  }
}

}  // namespace galvaplan::optimal_control::detail
