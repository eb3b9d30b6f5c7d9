// The spiral sway and brown noise of the cell axis (Ogawa et al. 2006, Sec. 3.5).
//
// A real cell swims along a spiral; projected on the plane its axis sways about the direction
// of the spiral axis X̄. With the paper's sine path X̄ = V_X̄ t, Ȳ = V_Ȳ cos ω t, the axis makes
// the angle
//   φ̄(t) = arctan( −ω (V_Ȳ / V_X̄) sin(ω t / V_X̄ + θ) )
// with X̄, and the heading state φ of the model is the direction of X̄. The phase θ is where on
// its spiral the cell is at t = 0: the paper's formula has θ = 0; a population of cells has θ
// uniform in [0, 2π) (every Monte-Carlo run draws it per cell). The sway's period is
// T = 2π V_X̄ / ω (π s for the paper's values). Sec. 3.5 then writes
// "φ ← φ + φ̄" and "φ ← φ (1 + N)" with N a brown noise. galvaplan reads this as: the angle that
// the cilia act at (torque, propulsion magnitude and direction) is
//   φ_axis(t) = (φ + φ̄(t)) · (1 + N(t)),
// while φ itself evolves by the model's equations. N is a Brownian path, N(0) = 0,
// N(t_k) = N(t_{k−1}) + σ √Δ ξ_k (ξ_k standard normal, Δ = noise_interval), linear in between.
// Paper values: ω = 2, V_X̄ = V_Ȳ = 1, σ = 8.0e-9 (the paper gives "a brown noise with the
// magnitude of 8.0 × 10⁻⁹"; we take it per √s). docs/simulation.md discusses the reading.
#pragma once

#include <cstdint>
#include <vector>

namespace galvaplan::model {

struct SwayParameters {
  bool spiral = true;               ///< include φ̄(t)
  double angular_velocity = 2.0;    ///< ω [rad/s]
  double amplitude_x = 1.0;         ///< V_X̄ (only the ratios ω V_Ȳ / V_X̄, ω / V_X̄ enter)
  double amplitude_y = 1.0;         ///< V_Ȳ
  double noise_magnitude = 8.0e-9;  ///< σ [1/√s]; 0 disables the noise
  double noise_interval = 1.0e-3;   ///< Δ [s] between noise samples
  double phase = 0.0;               ///< θ [rad]: the spiral's phase at t = 0

  /// T = 2π V_X̄ / ω [s]; +inf when ω = 0 (no sway).
  [[nodiscard]] double Period() const;

  /// Throws std::invalid_argument naming the parameter when invalid.
  void Validate() const;
};

/// One realization of the sway over [0, duration]. Cheap to evaluate; thread-safe to read.
class SwayPath {
 public:
  /// Draws the noise path from `seed` (the same seed gives the same path on every platform
  /// with the same standard library). Throws std::invalid_argument on invalid parameters.
  SwayPath(const SwayParameters& params, double duration, std::uint64_t seed);
  /// The no-sway path (φ̄ = 0, N = 0), ready for Reset.
  SwayPath() {
    params_.spiral = false;
    params_.noise_magnitude = 0.0;
  }

  /// Redraws the path in place (keeps the storage of the noise samples: no allocation when the
  /// new path is not longer than the largest before).
  void Reset(const SwayParameters& params, double duration, std::uint64_t seed);

  /// φ̄(t) [rad].
  [[nodiscard]] double SpiralAngle(double t) const;
  /// dφ̄/dt [rad/s]: the rate at which the sway turns the body axis.
  [[nodiscard]] double SpiralRate(double t) const;
  /// d²φ̄/dt² [rad/s²] (a planner's second derivatives need it).
  [[nodiscard]] double SpiralAcceleration(double t) const;
  /// N(t) (dimensionless).
  [[nodiscard]] double Noise(double t) const;
  /// (φ + φ̄(t)) (1 + N(t)) [rad].
  [[nodiscard]] double AxisAngle(double t, double heading) const {
    return (heading + SpiralAngle(t)) * (1.0 + Noise(t));
  }
  [[nodiscard]] const SwayParameters& parameters() const { return params_; }

 private:
  SwayParameters params_;
  double slope_ = 0.0, frequency_ = 0.0;  // ω V_Ȳ / V_X̄ and ω / V_X̄
  std::vector<double> noise_;
};

/// d²φ̄/dt² of the spiral φ̄ = atan(−a sin(arg)), arg = ν t + θ, with a = `slope` and ν =
/// `frequency` (SwayPath::SpiralAcceleration's closed form, for code that holds the spiral's
/// parameters without a SwayPath).
double SpiralAccelerationAt(double slope, double frequency, double arg) noexcept;

/// A well-mixed 64-bit seed for item `index` of a run seeded with `seed` (SplitMix64), so that
/// every cell of a Monte-Carlo run has its own stream whatever the thread that simulates it.
std::uint64_t StreamSeed(std::uint64_t seed, std::uint64_t index);

}  // namespace galvaplan::model
