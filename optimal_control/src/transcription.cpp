#include "transcription.hpp"

#include <array>
#include <cmath>
#include <stdexcept>
#include <unsupported/Eigen/AutoDiff>

namespace galvaplan::optimal_control::detail {
namespace {

constexpr double kInfinity = 2e19;  // beyond Ipopt's 1e19: no bound
constexpr int kNonlinear = 7;       // (φ_a, ex_a, ey_a, φ_b, ex_b, ey_b, T)
constexpr double kBackOff = 1e-5;   // relative back-off of the field bounds

using Jet = Eigen::AutoDiffScalar<Eigen::Matrix<double, kNonlinear, 1>>;
using Jet2 = Eigen::AutoDiffScalar<Eigen::Matrix<Jet, kNonlinear, 1>>;

}  // namespace

Transcription::Transcription(const model::Scenario& scenario,
                             const CollocationSolver::Options& options, int intervals_per_leg)
    : scenario_(scenario),
      options_(options),
      dynamics_(scenario.cell, options.kink_smoothing),
      legs_(static_cast<int>(scenario.waypoints.size())),
      n_(intervals_per_leg) {
  if (n_ < 2) throw std::invalid_argument("collocation needs at least 2 intervals per leg");
  if (scenario.field.max_rate) rate_limit_ = *scenario.field.max_rate / kVoltsPerMetrePerUnit;
  const int intervals = legs_ * n_;
  for (int i = 0; i < intervals; ++i) {
    for (int r = 0; r < 3; ++r)
      AddRow(Kind::kDefect, i, r, 0.0, 0.0);
  }
  // Bounds are backed off by kBackOff (relative) so that Ipopt's constraint tolerance never
  // turns into a violation that the exact verification reports.
  const double e_min = (1.0 + kBackOff) * scenario.field.min_magnitude / kVoltsPerMetrePerUnit;
  const double e_max = (1.0 - kBackOff) * scenario.field.max_magnitude / kVoltsPerMetrePerUnit;
  rate_limit_ *= 1.0 - kBackOff;
  for (int j = 0; j < nodes(); ++j)
    AddRow(Kind::kMagnitude, j, 0, e_min * e_min, e_max * e_max);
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
    AddRow(Kind::kWaypoint, k, (k + 1) * n_, -kInfinity, r * r);
    if (w.heading) {
      AddRow(Kind::kHeading, k, (k + 1) * n_, std::cos(shrink * w.heading_tolerance), kInfinity);
    }
  }
  for (std::size_t o = 0; o < scenario.obstacles.size(); ++o) {
    const double r = (scenario.obstacles[o].radius + options.obstacle_margin) / kMetresPerUnit;
    for (int j = 1; j < nodes(); ++j)
      AddRow(Kind::kObstacle, static_cast<int>(o), j, r * r, kInfinity);
    for (int i = 0; i < intervals; ++i) {
      AddRow(Kind::kObstacle, static_cast<int>(o), -i - 1, r * r, kInfinity);
    }
  }
  if (scenario.max_duration) AddRow(Kind::kDuration, 0, 0, -kInfinity, *scenario.max_duration);

  // Record the sparsity once, at a harmless point.
  Eigen::VectorXd z = Eigen::VectorXd::Constant(num_variables(), 0.5);
  for (int j = 0; j < nodes(); ++j)
    z[Index(j, 3)] = 1.0;
  jacobian_.Begin(nullptr);
  EmitJacobian(z);
  jacobian_.End();
  hessian_.Begin(nullptr);
  EmitHessian(z, 1.0, Eigen::VectorXd::Ones(num_constraints()));
  hessian_.End();
}

void Transcription::AddRow(Kind kind, int a, int b, double lower, double upper) {
  rows_.push_back({kind, a, b});
  lower_.conservativeResize(lower_.size() + 1);
  upper_.conservativeResize(upper_.size() + 1);
  lower_[lower_.size() - 1] = lower;
  upper_[upper_.size() - 1] = upper;
}

Eigen::Vector3d Transcription::Rates(double heading, double ex, double ey) const {
  const Eigen::Vector3d f =
      dynamics_.RatesT<double>(heading, kVoltsPerMetrePerUnit * ex, kVoltsPerMetrePerUnit * ey);
  return {f[0] / kMetresPerUnit, f[1] / kMetresPerUnit, f[2]};
}

namespace {

// The nonlinear part D of interval i's defect (the defect is x_b − x_a + D) for any scalar.
// Written component by component: Eigen's matrix expressions do not mix nested AutoDiff
// scalars with doubles.
template <typename T>
std::array<T, 3> DefectPart(const model::OverdampedDynamics& dyn, bool hermite_simpson, int n,
                            const T* w) {
  auto f = [&](const T& phi, const T& ex, const T& ey) {
    const Eigen::Matrix<T, 3, 1> r =
        dyn.RatesT<T>(phi, T(kVoltsPerMetrePerUnit * ex), T(kVoltsPerMetrePerUnit * ey));
    return std::array<T, 3>{T(r[0] / kMetresPerUnit), T(r[1] / kMetresPerUnit), r[2]};
  };
  const T h = w[6] / static_cast<double>(n);
  const std::array<T, 3> fa = f(w[0], w[1], w[2]);
  const std::array<T, 3> fb = f(w[3], w[4], w[5]);
  std::array<T, 3> out;
  if (!hermite_simpson) {
    for (int c = 0; c < 3; ++c)
      out[c] = -(h / 2.0) * (fa[c] + fb[c]);
    return out;
  }
  // Only φ_m enters f at the midpoint (f does not depend on X, Y).
  const T phi_m = 0.5 * (w[0] + w[3]) + (h / 8.0) * (fa[2] - fb[2]);
  const std::array<T, 3> fm = f(phi_m, T(0.5 * (w[1] + w[4])), T(0.5 * (w[2] + w[5])));
  for (int c = 0; c < 3; ++c)
    out[c] = -(h / 6.0) * (fa[c] + 4.0 * fm[c] + fb[c]);
  return out;
}

}  // namespace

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
  for (int k = 0; k < legs_; ++k) {
    lower[DurationIndex(k)] = 1e-3;
    upper[DurationIndex(k)] = scenario_.max_duration.value_or(1e3);
  }
}

double Transcription::NodeTime(const Eigen::VectorXd& z, int node) const {
  double t = 0.0;
  for (int k = 0; k < legs_ && node > 0; ++k) {
    const int steps = std::min(node, n_);
    t += z[DurationIndex(k)] * steps / n_;
    node -= steps;
  }
  return t;
}

double Transcription::Objective(const Eigen::VectorXd& z) const {
  double value = 0.0;
  const bool energy = scenario_.objective == model::Objective::kMinEnergy;
  for (int i = 0; i < legs_ * n_; ++i) {
    const double dx = z[Index(i + 1, 3)] - z[Index(i, 3)], dy = z[Index(i + 1, 4)] - z[Index(i, 4)];
    value += options_.rate_penalty * (dx * dx + dy * dy);
    if (energy) {
      const double h = z[DurationIndex(i / n_)] / n_;
      const double ea = z[Index(i, 3)] * z[Index(i, 3)] + z[Index(i, 4)] * z[Index(i, 4)];
      const double eb =
          z[Index(i + 1, 3)] * z[Index(i + 1, 3)] + z[Index(i + 1, 4)] * z[Index(i + 1, 4)];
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
  for (int i = 0; i < legs_ * n_; ++i) {
    for (int c : {3, 4}) {
      const double d = z[Index(i + 1, c)] - z[Index(i, c)];
      grad[Index(i + 1, c)] += 2.0 * options_.rate_penalty * d;
      grad[Index(i, c)] -= 2.0 * options_.rate_penalty * d;
    }
    if (energy) {
      const int t = DurationIndex(i / n_);
      const double h = z[t] / n_;
      double sum = 0.0;
      for (int node : {i, i + 1}) {
        for (int c : {3, 4}) {
          grad[Index(node, c)] += h * z[Index(node, c)];
          sum += z[Index(node, c)] * z[Index(node, c)];
        }
      }
      grad[t] += 0.5 * sum / n_;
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
          const double w[kNonlinear] = {
              z[Index(i, 2)],     z[Index(i, 3)],     z[Index(i, 4)],          z[Index(i + 1, 2)],
              z[Index(i + 1, 3)], z[Index(i + 1, 4)], z[DurationIndex(i / n_)]};
          const std::array<double, 3> d = DefectPart<double>(dynamics_, hs, n_, w);
          for (int c = 0; c < 3; ++c)
            defect[c] = d[c] + z[Index(i + 1, c)] - z[Index(i, c)];
          defect_interval = i;
        }
        g[r] = defect[row.b];
        break;
      }
      case Kind::kMagnitude:
        g[r] = z[Index(row.a, 3)] * z[Index(row.a, 3)] + z[Index(row.a, 4)] * z[Index(row.a, 4)];
        break;
      case Kind::kMidMagnitude: {
        const int i = row.a;
        g[r] = z[Index(i, 3)] * z[Index(i + 1, 3)] + z[Index(i, 4)] * z[Index(i + 1, 4)];
        break;
      }
      case Kind::kRate: {
        const int i = row.a;
        const double dx = z[Index(i + 1, 3)] - z[Index(i, 3)];
        const double dy = z[Index(i + 1, 4)] - z[Index(i, 4)];
        const double h = z[DurationIndex(i / n_)] / n_;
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
        double x, y;
        if (row.b >= 0) {
          x = z[Index(row.b, 0)];
          y = z[Index(row.b, 1)];
        } else {
          const int i = -row.b - 1;
          x = 0.5 * (z[Index(i, 0)] + z[Index(i + 1, 0)]);
          y = 0.5 * (z[Index(i, 1)] + z[Index(i + 1, 1)]);
        }
        g[r] = (x - c.x()) * (x - c.x()) + (y - c.y()) * (y - c.y());
        break;
      }
      case Kind::kDuration: {
        double sum = 0.0;
        for (int k = 0; k < legs_; ++k)
          sum += z[DurationIndex(k)];
        g[r] = sum;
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
        const int cols[kNonlinear] = {Index(i, 2),          Index(i, 3),     Index(i, 4),
                                      Index(i + 1, 2),      Index(i + 1, 3), Index(i + 1, 4),
                                      DurationIndex(i / n_)};
        if (i != defect_interval) {
          Jet w[kNonlinear];
          for (int v = 0; v < kNonlinear; ++v)
            w[v] = Jet(z[cols[v]], kNonlinear, v);
          const auto D = DefectPart<Jet>(dynamics_, hs, n_, w);
          for (int c = 0; c < 3; ++c)
            dD.row(c) = D[c].derivatives().transpose();
          defect_interval = i;
        }
        const int c = row.b;
        if (c < 2) {
          J.Add(r, Index(i, c), -1.0);
          J.Add(r, Index(i + 1, c), 1.0);
        }
        for (int v = 0; v < kNonlinear; ++v) {
          double value = dD(c, v);
          if (c == 2 && v == 0) value -= 1.0;  // −φ_a
          if (c == 2 && v == 3) value += 1.0;  // +φ_b
          J.Add(r, cols[v], value);
        }
        break;
      }
      case Kind::kMagnitude:
        J.Add(r, Index(row.a, 3), 2.0 * z[Index(row.a, 3)]);
        J.Add(r, Index(row.a, 4), 2.0 * z[Index(row.a, 4)]);
        break;
      case Kind::kMidMagnitude: {
        const int i = row.a;
        for (int c : {3, 4}) {
          J.Add(r, Index(i, c), z[Index(i + 1, c)]);
          J.Add(r, Index(i + 1, c), z[Index(i, c)]);
        }
        break;
      }
      case Kind::kRate: {
        const int i = row.a;
        for (int c : {3, 4}) {
          const double d = z[Index(i + 1, c)] - z[Index(i, c)];
          J.Add(r, Index(i, c), -2.0 * d);
          J.Add(r, Index(i + 1, c), 2.0 * d);
        }
        const int t = DurationIndex(i / n_);
        J.Add(r, t, -2.0 * rate_limit_ * rate_limit_ * z[t] / (double(n_) * n_));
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
          const int i = -row.b - 1;
          const double x = 0.5 * (z[Index(i, 0)] + z[Index(i + 1, 0)]);
          const double y = 0.5 * (z[Index(i, 1)] + z[Index(i + 1, 1)]);
          for (int node : {i, i + 1}) {
            J.Add(r, Index(node, 0), x - c.x());
            J.Add(r, Index(node, 1), y - c.y());
          }
        }
        break;
      }
      case Kind::kDuration:
        for (int k = 0; k < legs_; ++k)
          J.Add(r, DurationIndex(k), 1.0);
        break;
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
  for (int i = 0; i < legs_ * n_; ++i) {
    const double p = 2.0 * sigma * options_.rate_penalty;
    for (int c : {3, 4}) {
      H.Add(Index(i, c), Index(i, c), p, true);
      H.Add(Index(i + 1, c), Index(i + 1, c), p, true);
      H.Add(Index(i + 1, c), Index(i, c), -p, true);
    }
    if (energy) {
      const int t = DurationIndex(i / n_);
      for (int node : {i, i + 1}) {
        for (int c : {3, 4}) {
          H.Add(Index(node, c), Index(node, c), sigma * z[t] / n_, true);
          H.Add(t, Index(node, c), sigma * z[Index(node, c)] / n_, true);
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
        const int cols[kNonlinear] = {Index(i, 2),          Index(i, 3),     Index(i, 4),
                                      Index(i + 1, 2),      Index(i + 1, 3), Index(i + 1, 4),
                                      DurationIndex(i / n_)};
        Jet2 w[kNonlinear];
        for (int v = 0; v < kNonlinear; ++v) {
          w[v].value() = Jet(z[cols[v]], kNonlinear, v);
          w[v].derivatives() = Eigen::Matrix<Jet, kNonlinear, 1>::Constant(Jet(0.0));
          w[v].derivatives()[v] = Jet(1.0);
        }
        const auto D = DefectPart<Jet2>(dynamics_, hs, n_, w);
        const Jet2 weighted = lambda[r] * D[0] + lambda[r + 1] * D[1] + lambda[r + 2] * D[2];
        for (int a = 0; a < kNonlinear; ++a) {
          for (int b = 0; b <= a; ++b) {
            H.Add(cols[a], cols[b], weighted.derivatives()[a].derivatives()[b], true);
          }
        }
        break;
      }
      case Kind::kMagnitude:
        H.Add(Index(row.a, 3), Index(row.a, 3), 2.0 * l, true);
        H.Add(Index(row.a, 4), Index(row.a, 4), 2.0 * l, true);
        break;
      case Kind::kMidMagnitude: {
        const int i = row.a;
        for (int c : {3, 4})
          H.Add(Index(i + 1, c), Index(i, c), l, true);
        break;
      }
      case Kind::kRate: {
        const int i = row.a;
        for (int c : {3, 4}) {
          H.Add(Index(i, c), Index(i, c), 2.0 * l, true);
          H.Add(Index(i + 1, c), Index(i + 1, c), 2.0 * l, true);
          H.Add(Index(i + 1, c), Index(i, c), -2.0 * l, true);
        }
        const int t = DurationIndex(i / n_);
        H.Add(t, t, -2.0 * l * rate_limit_ * rate_limit_ / (double(n_) * n_), true);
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
          const int i = -row.b - 1;
          for (int c : {0, 1}) {
            H.Add(Index(i, c), Index(i, c), 0.5 * l, true);
            H.Add(Index(i + 1, c), Index(i + 1, c), 0.5 * l, true);
            H.Add(Index(i + 1, c), Index(i, c), 0.5 * l, true);
          }
        }
        break;
      case Kind::kDuration:
        break;
    }
  }
}

}  // namespace galvaplan::optimal_control::detail
