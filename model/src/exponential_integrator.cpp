// ETDRK4 for the full model; the maths is at the top of integrators.hpp.
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

#include "galvaplan/model/integrators.hpp"
#include "simulation_driver.hpp"

namespace galvaplan::model {
namespace {

// φ_0(z) … φ_4(z) for real z ≤ 0: Taylor series for small |z| (no cancellation), the recurrence
// φ_{j+1} = (φ_j − 1/j!) / z otherwise (no amplification of errors for |z| ≥ 2).
std::array<double, 5> PhiFunctions(double z) {
  std::array<double, 5> phi{};
  if (std::abs(z) < 2.0) {
    for (int j = 0; j < 5; ++j) {
      double term = 1.0;
      for (int k = 2; k <= j; ++k)
        term /= k;  // 1/j!
      double sum = 0.0;
      for (int m = 0; m < 40; ++m) {
        sum += term;
        term *= z / (m + j + 1);
        if (std::abs(term) < 1e-18 * std::abs(sum)) break;
      }
      phi[static_cast<std::size_t>(j)] = sum;
    }
  } else {
    phi[0] = std::exp(z);
    double factorial = 1.0;
    for (int j = 0; j < 4; ++j) {
      if (j > 0) factorial *= j;
      phi[static_cast<std::size_t>(j + 1)] =
          (phi[static_cast<std::size_t>(j)] - 1.0 / factorial) / z;
    }
  }
  return phi;
}

// Scalar coefficients of one 2×2 drag block for step h.
struct BlockCoefficients {
  double e_half, p1_half, p2_half;  // φ0, φ1, φ2 at z/2
  double e_full, p1;                // φ0, φ1 at z
  double w1, w2, w3;  // velocity weights: φ1 − 3φ2 + 4φ3, 2φ2 − 4φ3, 4φ3 − φ2
  double W1, W2, W3;  // position weights: φ2 − 3φ3 + 4φ4, 2φ3 − 4φ4, 4φ4 − φ3

  static BlockCoefficients For(double rate, double h) {
    const double z = -rate * h;
    const auto half = PhiFunctions(0.5 * z);
    const auto full = PhiFunctions(z);
    BlockCoefficients c;
    c.e_half = half[0];
    c.p1_half = half[1];
    c.p2_half = half[2];
    c.e_full = full[0];
    c.p1 = full[1];
    c.w1 = full[1] - 3.0 * full[2] + 4.0 * full[3];
    c.w2 = 2.0 * full[2] - 4.0 * full[3];
    c.w3 = 4.0 * full[3] - full[2];
    c.W1 = full[2] - 3.0 * full[3] + 4.0 * full[4];
    c.W2 = 2.0 * full[3] - 4.0 * full[4];
    c.W3 = 4.0 * full[4] - full[3];
    return c;
  }
};

struct StepCoefficients {
  double h = -1.0;
  BlockCoefficients translation, rotation;
};

template <typename Axis>
class EtdStepper {
 public:
  using State = FullDynamics::State;
  static constexpr bool kAdaptive = false;

  EtdStepper(const FullDynamics& dyn, const FieldSchedule& schedule, double max_step, Axis axis)
      : dyn_(dyn), schedule_(schedule), max_step_(max_step), axis_(axis) {}

  double max_step() const { return max_step_; }
  double initial_step() const { return max_step_; }

  // ETDRK4 in the slow–fast coordinates u = (s, v): s = p + v/k (X + Ẋ/k, Y + Ẏ/k, φ + φ̇/κ)
  // and v the velocities. Then ṡ = n(p)/k and v̇ = −k v + n(p) with p = s − v/k: the linear
  // part is diagonal (0 for s, −k for v), the slow components get classical RK4 weights and the
  // fast ones enter the forcing only through v/k. (In the original coordinates the block
  // [[0, 1], [0, −k]] mixes fast into slow and the method drops to first order in φ.)
  void Advance(double t, const State& y, double h, State& out) {
    const StepCoefficients& c = Coefficients(h);
    const double kt = dyn_.translational_rate(), kr = dyn_.rotational_rate();
    Slow u0;
    u0.s = {y[0] + y[2] / kt, y[1] + y[3] / kt, y[4] + y[5] / kr};
    u0.v = {y[2], y[3], y[5]};
    const double hh = 0.5 * h;
    const Eigen::Vector3d nu = Forcing(t, u0.Heading(kr));
    Slow a, b, s;
    HalfStep(c, hh, u0, nu, a);
    const Eigen::Vector3d na = Forcing(t + hh, a.Heading(kr));
    HalfStep(c, hh, u0, na, b);
    const Eigen::Vector3d nb = Forcing(t + hh, b.Heading(kr));
    HalfStep(c, hh, a, (2.0 * nb - nu).eval(), s);
    const Eigen::Vector3d nc = Forcing(t + h, s.Heading(kr), /*left_limit=*/true);
    const Eigen::Vector3d inv_rate(1.0 / kt, 1.0 / kt, 1.0 / kr);
    // Slow part: RK4 (the φ-functions of 0 are 1/j!).
    const Eigen::Vector3d s_new =
        u0.s + (h / 6.0) * (nu + 2.0 * (na + nb) + nc).cwiseProduct(inv_rate);
    const BlockCoefficients* blocks[3] = {&c.translation, &c.translation, &c.rotation};
    Eigen::Vector3d v_new;
    for (int i = 0; i < 3; ++i) {
      const BlockCoefficients& w = *blocks[i];
      v_new[i] = w.e_full * u0.v[i] + h * (w.w1 * nu[i] + w.w2 * (na[i] + nb[i]) + w.w3 * nc[i]);
    }
    out[0] = s_new[0] - v_new[0] / kt;
    out[1] = s_new[1] - v_new[1] / kt;
    out[2] = v_new[0];
    out[3] = v_new[1];
    out[4] = s_new[2] - v_new[2] / kr;
    out[5] = v_new[2];
  }

 private:
  struct Slow {
    Eigen::Vector3d s, v;
    double Heading(double kr) const { return s[2] - v[2] / kr; }
  };

  // The forcing at time t; a step's last stage uses the field's left limit, so a step that
  // lands on a jump never sees the value after it.
  Eigen::Vector3d Forcing(double t, double heading, bool left_limit = false) {
    // Re-stepping from the same start (event location) asks for the same first stage again.
    if (t == last_t_ && heading == last_heading_ && left_limit == last_left_) return last_forcing_;
    last_t_ = t;
    last_heading_ = heading;
    last_left_ = left_limit;
    const FieldVector e =
        left_limit ? schedule_.LeftLimitAt(t, &hint_) : schedule_.FieldAt(t, &hint_);
    last_forcing_ = dyn_.Forcing(axis_(t, heading), e);
    return last_forcing_;
  }

  const StepCoefficients& Coefficients(double h) {
    for (StepCoefficients& c : cache_) {
      if (c.h == h) return c;
    }
    StepCoefficients& slot = cache_[next_slot_];
    next_slot_ = (next_slot_ + 1) % cache_.size();
    slot.h = h;
    slot.translation = BlockCoefficients::For(dyn_.translational_rate(), h);
    slot.rotation = BlockCoefficients::For(dyn_.rotational_rate(), h);
    return slot;
  }

  // Half step of ETDRK4: s' = s + (h/2) n / k, v' = e^{z/2} v + (h/2) φ1(z/2) n.
  void HalfStep(const StepCoefficients& c, double hh, const Slow& u, const Eigen::Vector3d& n,
                Slow& out) const {
    const double kt = dyn_.translational_rate(), kr = dyn_.rotational_rate();
    out.s = u.s + hh * Eigen::Vector3d(n[0] / kt, n[1] / kt, n[2] / kr);
    out.v[0] = c.translation.e_half * u.v[0] + hh * c.translation.p1_half * n[0];
    out.v[1] = c.translation.e_half * u.v[1] + hh * c.translation.p1_half * n[1];
    out.v[2] = c.rotation.e_half * u.v[2] + hh * c.rotation.p1_half * n[2];
  }

  const FullDynamics& dyn_;
  const FieldSchedule& schedule_;
  double max_step_;
  Axis axis_;
  std::size_t hint_ = 0;
  std::array<StepCoefficients, 3> cache_{};
  std::size_t next_slot_ = 0;
  double last_t_ = std::numeric_limits<double>::quiet_NaN();
  double last_heading_ = 0.0;
  bool last_left_ = false;
  Eigen::Vector3d last_forcing_ = Eigen::Vector3d::Zero();
};

}  // namespace

void ExponentialIntegrator::Options::Validate() const {
  if (!std::isfinite(max_step) || max_step <= 0.0 || max_step > 1.0) {
    throw std::invalid_argument("ExponentialIntegrator max_step must be in (0, 1] s, got " +
                                std::to_string(max_step));
  }
}

ExponentialIntegrator::ExponentialIntegrator(const FullDynamics& dynamics, const Options& options)
    : dynamics_(dynamics), options_(options) {
  options_.Validate();
}

SimulationResult<FullDynamics::State> ExponentialIntegrator::Simulate(
    const FullDynamics::State& initial, const FieldSchedule& schedule,
    const SimulationOptions& options, const SwayPath* sway) const {
  if (!initial.allFinite()) throw std::invalid_argument("initial state must be finite");
  if (sway) {
    EtdStepper<detail::WithSway> stepper(dynamics_, schedule, options_.max_step,
                                         detail::WithSway{sway});
    return detail::SimulationDriver(stepper, schedule, options).Run(initial);
  }
  EtdStepper<detail::NoSway> stepper(dynamics_, schedule, options_.max_step, detail::NoSway{});
  return detail::SimulationDriver(stepper, schedule, options).Run(initial);
}

}  // namespace galvaplan::model
