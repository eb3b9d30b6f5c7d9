// One ETDRK4 step of the full model (private): the scheme of integrators.hpp, written once for
// the schedule integrator (ExponentialIntegrator) and the closed-loop plant (plant.hpp). The
// caller supplies the forcing N(t, φ) = (F cos φ_axis / M, F sin φ_axis / M, τ / I) through a
// functor, so the field (a schedule, a held actuator value, a lagged response) and the angle
// the cilia act at (the heading, or the swayed axis) are the caller's business.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstddef>

#include "galvaplan/model/dynamics.hpp"

namespace galvaplan::model::detail {

// φ_0(z) … φ_4(z) for real z ≤ 0: Taylor series for small |z| (no cancellation), the recurrence
// φ_{j+1} = (φ_j − 1/j!) / z otherwise (no amplification of errors for |z| ≥ 2).
inline std::array<double, 5> PhiFunctions(double z) {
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

// ETDRK4 steps of one FullDynamics, with the coefficients of the last three step sizes cached.
class Etdrk4 {
 public:
  explicit Etdrk4(const FullDynamics& dynamics) : dyn_(dynamics) {}

  // ETDRK4 in the slow–fast coordinates u = (s, v): s = p + v/k (X + Ẋ/k, Y + Ẏ/k, φ + φ̇/κ)
  // and v the velocities. Then ṡ = n(p)/k and v̇ = −k v + n(p) with p = s − v/k: the linear
  // part is diagonal (0 for s, −k for v), the slow components get classical RK4 weights and the
  // fast ones enter the forcing only through v/k. (In the original coordinates the block
  // [[0, 1], [0, −k]] mixes fast into slow and the method drops to first order in φ.)
  //
  // `forcing(t, heading, left_limit)` returns N at time t for heading state φ; the last stage
  // (t + h) asks with left_limit = true, so a step that lands on a jump never sees the value
  // after it.
  template <typename Forcing>
  void Advance(double t, const FullDynamics::State& y, double h, Forcing&& forcing,
               FullDynamics::State& out) {
    const StepCoefficients& c = Coefficients(h);
    const double kt = dyn_.translational_rate(), kr = dyn_.rotational_rate();
    Slow u0;
    u0.s = {y[0] + y[2] / kt, y[1] + y[3] / kt, y[4] + y[5] / kr};
    u0.v = {y[2], y[3], y[5]};
    const double hh = 0.5 * h;
    const Eigen::Vector3d nu = forcing(t, u0.Heading(kr), false);
    Slow a, b, s;
    HalfStep(c, hh, u0, nu, a);
    const Eigen::Vector3d na = forcing(t + hh, a.Heading(kr), false);
    HalfStep(c, hh, u0, na, b);
    const Eigen::Vector3d nb = forcing(t + hh, b.Heading(kr), false);
    HalfStep(c, hh, a, (2.0 * nb - nu).eval(), s);
    const Eigen::Vector3d nc = forcing(t + h, s.Heading(kr), true);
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

  [[nodiscard]] const FullDynamics& dynamics() const { return dyn_; }

 private:
  struct StepCoefficients {
    double h = -1.0;
    BlockCoefficients translation, rotation;
  };
  struct Slow {
    Eigen::Vector3d s, v;
    double Heading(double kr) const { return s[2] - v[2] / kr; }
  };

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
  std::array<StepCoefficients, 3> cache_{};
  std::size_t next_slot_ = 0;
};

}  // namespace galvaplan::model::detail
