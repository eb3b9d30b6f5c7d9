// Sway, noise and the Monte-Carlo runner: reproducible by seed, independent of threads.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <thread>
#include <utility>
#include <vector>

#include "galvaplan/model/monte_carlo.hpp"
#include "galvaplan/model/sway.hpp"

namespace galvaplan::model {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

TEST(SwayPath, SpiralAngleIsThePapersArctan) {
  SwayParameters p;
  p.noise_magnitude = 0.0;
  const SwayPath sway(p, 10.0, 1);
  // φ̄(t) = arctan(−ω V_Ȳ/V_X̄ sin(ω t / V_X̄)); ω = 2, V = 1: amplitude atan(2) = 63.43°.
  for (double t : {0.0, 0.3, 0.785398, 2.0, 7.1}) {
    EXPECT_NEAR(sway.SpiralAngle(t), std::atan(-2.0 * std::sin(2.0 * t)), 1e-15);
  }
  EXPECT_NEAR(sway.SpiralAngle(3 * std::numbers::pi / 4), std::atan(2.0), 1e-12);
  EXPECT_EQ(sway.Noise(5.0), 0.0);
}

TEST(SwayPath, NoiseIsABrownianPathWithTheGivenMagnitude) {
  SwayParameters p;
  p.noise_magnitude = 0.3;  // large, for statistics; the paper's 8e-9 scales the same path
  p.noise_interval = 1e-3;
  const double duration = 200.0;
  const SwayPath sway(p, duration, 42);
  // Increments over Δ are N(0, σ²Δ): the sample variance of 2e5 of them is within 1 % (its
  // relative standard error is √(2/n) = 0.3 %), the mean within 4 standard errors.
  const int n = 200000;
  double sum = 0.0, sum2 = 0.0;
  for (int k = 0; k < n; ++k) {
    const double d = sway.Noise((k + 1) * 1e-3) - sway.Noise(k * 1e-3);
    sum += d;
    sum2 += d * d;
  }
  const double var = sum2 / n - (sum / n) * (sum / n);
  EXPECT_NEAR(var / (0.09 * 1e-3), 1.0, 0.01);
  EXPECT_NEAR(sum / n, 0.0, 4.0 * std::sqrt(0.09 * 1e-3 / n));
  // Same seed, same path; other seed, other path.
  EXPECT_EQ(SwayPath(p, duration, 42).Noise(123.4567), sway.Noise(123.4567));
  EXPECT_NE(SwayPath(p, duration, 43).Noise(123.4567), sway.Noise(123.4567));
}

TEST(SwayParameters, RejectsInvalidValues) {
  SwayParameters p;
  p.noise_interval = 0.0;
  EXPECT_THROW(p.Validate(), std::invalid_argument);
  p = {};
  p.amplitude_x = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(p.Validate(), std::invalid_argument);
}

MonteCarloOptions Figure8Options(int threads, std::uint64_t seed) {
  MonteCarloOptions o;
  o.cells = 10;
  o.seed = seed;
  o.threads = threads;
  return o;
}

TEST(MonteCarlo, IdenticalBySeedWhateverTheThreadCount) {
  const CellParameters base;
  SimulationOptions so;
  so.duration = 4.0;
  so.output_interval = 0.05;
  const FieldSchedule field = FieldSchedule::Constant(FieldVector(500, 0));
  const auto start = FullDynamics::AtRest(0, 0, std::numbers::pi);
  MonteCarloOptions o = Figure8Options(1, 7);
  o.shape.length_sd = 5e-6;
  o.shape.width_sd = 1e-6;
  o.sway_parameters.noise_magnitude = 1e-3;  // visible differences between cells
  const auto one = RunMonteCarlo(base, start, field, so, o);
  o.threads = 2;
  const auto two = RunMonteCarlo(base, start, field, so, o);
  o.threads = 3;
  const auto three = RunMonteCarlo(base, start, field, so, o);
  ASSERT_EQ(one.size(), 10u);
  for (std::size_t i = 0; i < one.size(); ++i) {
    EXPECT_EQ(one[i].result.states, two[i].result.states) << i;  // bit for bit
    EXPECT_EQ(one[i].result.states, three[i].result.states) << i;
    EXPECT_EQ(one[i].parameters.half_length, two[i].parameters.half_length);
    EXPECT_TRUE(one[i].parameters.IsValid());
  }
  EXPECT_NE(one[0].result.final_state, one[1].result.final_state);  // cells differ
  o.seed = 8;
  const auto other = RunMonteCarlo(base, start, field, so, o);
  EXPECT_NE(other[0].result.final_state, one[0].result.final_state);  // seeds differ
}

TEST(MonteCarlo, EveryCellOfFigure8CompletesTheUTurn) {
  // Sec. 3.5: from 180° (zero torque), the spiral and the noise make all ten cells turn. With
  // its own spiral phase a cell may turn either way: to 15° or to 360° − 15°.
  SimulationOptions so;
  so.duration = 15.0;
  so.events.push_back(SimulationEvent::HeadingCrossing(15 * kDeg, true));
  so.events.push_back(SimulationEvent::HeadingCrossing(345 * kDeg, true));
  const auto cells =
      RunMonteCarlo(CellParameters{}, FullDynamics::AtRest(0, 0, std::numbers::pi),
                    FieldSchedule::Constant(FieldVector(500, 0)), so, Figure8Options(0, 2006));
  int clockwise = 0;
  for (const CellOutcome& c : cells) {
    EXPECT_TRUE(c.result.stopped_by_event);
    clockwise += c.result.final_state[FullDynamics::kHeading] < std::numbers::pi;
  }
  // The phases are uniform: both ways occur among ten cells (each way has probability ~1/2;
  // all ten one way has probability ~2e-3, and this seed is fixed).
  EXPECT_GT(clockwise, 0);
  EXPECT_LT(clockwise, 10);
  // Without the sway the cell stays at the equilibrium φ = π.
  MonteCarloOptions still = Figure8Options(0, 2006);
  still.sway = false;
  still.cells = 1;
  const auto stuck = RunMonteCarlo(CellParameters{}, FullDynamics::AtRest(0, 0, std::numbers::pi),
                                   FieldSchedule::Constant(FieldVector(500, 0)), so, still);
  EXPECT_FALSE(stuck[0].result.stopped_by_event);
}

TEST(MonteCarlo, EachCellHasItsOwnSpiralPhase) {
  // Without noise, cells differ only by their phase: with random phases the ten paths differ;
  // with the paper's fixed phase they coincide bit for bit.
  SimulationOptions so;
  so.duration = 2.0;
  MonteCarloOptions o = Figure8Options(0, 5);
  o.sway_parameters.noise_magnitude = 0.0;
  const auto start = FullDynamics::AtRest(0, 0, 0.5);
  const FieldSchedule field = FieldSchedule::Constant(FieldVector(500, 0));
  const auto random = RunMonteCarlo(CellParameters{}, start, field, so, o);
  o.random_phase = false;
  const auto fixed = RunMonteCarlo(CellParameters{}, start, field, so, o);
  for (std::size_t i = 1; i < random.size(); ++i) {
    EXPECT_NE(random[i].result.final_state, random[0].result.final_state) << i;
    EXPECT_EQ(fixed[i].result.final_state, fixed[0].result.final_state) << i;
  }
  const double p = DrawSwayPhase(5, 3);
  EXPECT_GE(p, 0.0);
  EXPECT_LT(p, 2 * std::numbers::pi);
  EXPECT_EQ(p, DrawSwayPhase(5, 3));
  EXPECT_NE(p, DrawSwayPhase(5, 4));
}

TEST(SwayPath, PhaseShiftsTheSpiralAndTheRateIsItsDerivative) {
  SwayParameters p;
  p.noise_magnitude = 0.0;
  p.phase = 1.1;
  const SwayPath sway(p, 10.0, 1);
  // Central differences: error ~ h² φ̄''' / 6 with |φ̄'''| ≲ 100 rad/s³ → 2e-9 at h = 1e-5, plus
  // rounding 1e-16 / h = 1e-11.
  constexpr double kH = 1e-5, kTol = 1e-8;
  for (double t : {0.0, 0.3, 1.7, 4.2}) {
    EXPECT_NEAR(sway.SpiralAngle(t), std::atan(-2.0 * std::sin(2.0 * t + 1.1)), 1e-15);
    const double fd = (sway.SpiralAngle(t + kH) - sway.SpiralAngle(t - kH)) / (2 * kH);
    EXPECT_NEAR(sway.SpiralRate(t), fd, kTol) << t;
    // The same bound for the rate's difference, with the fourth derivative ≲ 1e3 rad/s⁴: 2e-8.
    const double fd2 = (sway.SpiralRate(t + kH) - sway.SpiralRate(t - kH)) / (2 * kH);
    EXPECT_NEAR(sway.SpiralAcceleration(t), fd2, 10 * kTol) << t;
  }
  EXPECT_NEAR(p.Period(), std::numbers::pi, 1e-15);
}

TEST(MonteCarlo, RejectsInvalidOptions) {
  MonteCarloOptions o;
  o.cells = 0;
  EXPECT_THROW(o.Validate(), std::invalid_argument);
  o = {};
  o.shape.length_sd = -1.0;
  EXPECT_THROW(o.Validate(), std::invalid_argument);
}

}  // namespace
}  // namespace galvaplan::model

namespace galvaplan::model {
namespace {

// Progress is reported through the callback, on the calling thread, ending at (n, n); the
// library draws nothing itself.
TEST(MonteCarlo, ReportsProgressThroughItsCallback) {
  SimulationOptions so;
  so.duration = 0.5;
  so.output_interval = 0.01;
  MonteCarloOptions o;
  o.cells = 12;
  o.threads = 2;
  std::vector<std::pair<int, int>> calls;
  const auto caller = std::this_thread::get_id();
  bool same_thread = true;
  o.progress = [&](int done, int total) {
    calls.emplace_back(done, total);
    same_thread = same_thread && std::this_thread::get_id() == caller;
  };
  const auto cells = RunMonteCarlo(CellParameters{}, FullDynamics::AtRest(0, 0, 0),
                                   FieldSchedule::Constant(FieldVector(500, 0)), so, o);
  ASSERT_EQ(cells.size(), 12u);
  ASSERT_FALSE(calls.empty());
  EXPECT_EQ(calls.back(), std::make_pair(12, 12));
  for (std::size_t i = 1; i < calls.size(); ++i)
    EXPECT_LE(calls[i - 1].first, calls[i].first);
  EXPECT_TRUE(same_thread);
}

}  // namespace
}  // namespace galvaplan::model
