#include "galvaplan/model/sway.hpp"

#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>

namespace galvaplan::model {

void SwayParameters::Validate() const {
  auto check = [](const char* name, double v, bool positive) {
    if (!std::isfinite(v) || (positive ? v <= 0.0 : v < 0.0)) {
      throw std::invalid_argument(
          std::string("sway parameter ") + name + " = " + std::to_string(v) +
          (positive ? ": expected a finite positive number" : ": expected a finite number >= 0"));
    }
  };
  check("angular_velocity (omega)", angular_velocity, false);
  check("amplitude_x (V_Xbar)", amplitude_x, true);
  check("amplitude_y (V_Ybar)", amplitude_y, false);
  check("noise_magnitude", noise_magnitude, false);
  check("noise_interval", noise_interval, true);
  if (!std::isfinite(phase)) {
    throw std::invalid_argument("sway parameter phase = " + std::to_string(phase) +
                                ": expected a finite number");
  }
}

double SwayParameters::Period() const {
  if (!spiral || angular_velocity == 0.0) return std::numeric_limits<double>::infinity();
  return 2.0 * std::numbers::pi * amplitude_x / angular_velocity;
}

std::uint64_t StreamSeed(std::uint64_t seed, std::uint64_t index) {
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ULL * (index + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

SwayPath::SwayPath(const SwayParameters& params, double duration, std::uint64_t seed) {
  Reset(params, duration, seed);
}

void SwayPath::Reset(const SwayParameters& params, double duration, std::uint64_t seed) {
  params.Validate();
  params_ = params;
  if (!std::isfinite(duration) || duration < 0.0) {
    throw std::invalid_argument("SwayPath: duration must be finite and >= 0");
  }
  slope_ = params_.angular_velocity * params_.amplitude_y / params_.amplitude_x;
  frequency_ = params_.angular_velocity / params_.amplitude_x;
  if (params_.noise_magnitude > 0.0) {
    const auto samples = static_cast<std::size_t>(std::ceil(duration / params_.noise_interval)) + 2;
    noise_.resize(samples);
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> normal(0.0, 1.0);
    const double step = params_.noise_magnitude * std::sqrt(params_.noise_interval);
    noise_[0] = 0.0;
    for (std::size_t k = 1; k < samples; ++k)
      noise_[k] = noise_[k - 1] + step * normal(rng);
  } else {
    noise_.clear();
  }
}

double SwayPath::SpiralAngle(double t) const {
  if (!params_.spiral) return 0.0;
  return std::atan(-slope_ * std::sin(frequency_ * t + params_.phase));
}

double SwayPath::SpiralRate(double t) const {
  if (!params_.spiral) return 0.0;
  // d/dt arctan(−a sin(ν t + θ)) = −a ν cos(ν t + θ) / (1 + a² sin²(ν t + θ)).
  const double arg = frequency_ * t + params_.phase;
  const double s = slope_ * std::sin(arg);
  return -slope_ * frequency_ * std::cos(arg) / (1.0 + s * s);
}

double SpiralAccelerationAt(double slope, double frequency, double arg) noexcept {
  // φ̄ = atan(u), u = −a sin(arg): φ̄'' = u''/(1 + u²) − 2 u u'²/(1 + u²)², u'' = −ν² u.
  const double u = -slope * std::sin(arg), du = -slope * frequency * std::cos(arg);
  const double q = 1.0 + u * u;
  return -frequency * frequency * u / q - 2.0 * u * du * du / (q * q);
}

double SwayPath::SpiralAcceleration(double t) const {
  if (!params_.spiral) return 0.0;
  return SpiralAccelerationAt(slope_, frequency_, frequency_ * t + params_.phase);
}

double SwayPath::Noise(double t) const {
  if (noise_.empty() || t <= 0.0) return 0.0;
  const double u = t / params_.noise_interval;
  const auto k = static_cast<std::size_t>(u);
  if (k + 1 >= noise_.size()) return noise_.back();
  const double frac = u - static_cast<double>(k);
  return noise_[k] + frac * (noise_[k + 1] - noise_[k]);
}

}  // namespace galvaplan::model
