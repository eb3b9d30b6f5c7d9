// The off-axis propulsion maximum and the chattering it invites (docs/architecture.md, model facts,
// docs/model.md): a field flipping between ±75° about the heading faster than the cell turns drives
// it at the off-axis speed. Reference speeds from an independent implementation (the field-rate
// issue): 1649 µm/s at 50 Hz, 1600 µm/s at 10 Hz, for a square wave of that frequency at 5 V/cm.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "galvaplan/model/analysis.hpp"
#include "galvaplan/model/integrators.hpp"
#include "galvaplan/model/verification.hpp"

namespace galvaplan::model {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kTwoPercent = 0.02;

// Square wave of frequency f: the field at +75° for 1/(2f), then at −75°, … (jumps), 5 V/cm.
FieldSchedule Weave(double frequency, double duration) {
  std::vector<FieldSchedule::Row> rows;
  const double half = 0.5 / frequency;
  const int n = static_cast<int>(std::ceil(duration / half));
  for (int k = 0; k <= n; ++k) {
    const double a = (k % 2 ? -75.0 : 75.0) * kDeg;
    const FieldVector e(500 * std::cos(a), 500 * std::sin(a));
    if (k > 0) rows.push_back({k * half, rows.back().field});
    rows.push_back({k * half, e});
  }
  return FieldSchedule(rows);
}

double MeanSpeed(double frequency) {
  const double duration = 4.0;
  SimulationOptions so;
  so.duration = duration;
  const auto r = ExponentialIntegrator(FullDynamics(CellParameters{}), {1e-3})
                     .Simulate(FullDynamics::AtRest(0, 0, 0), Weave(frequency, duration), so);
  return std::hypot(r.final_state[0], r.final_state[1]) / duration;
}

TEST(Chattering, FastWeaveDrivesTheCellAtTheOffAxisSpeed) {
  EXPECT_NEAR(MeanSpeed(50.0) / 1649e-6, 1.0, kTwoPercent);
  EXPECT_NEAR(MeanSpeed(10.0) / 1600e-6, 1.0, kTwoPercent);
  // Aligned, the same field gives 2 v0 ≈ 800 µm/s: the weave doubles the speed.
  EXPECT_GT(MeanSpeed(50.0), 2.0 * TerminalSpeed(CellParameters{}, 0.0, 500.0));
}

TEST(Chattering, SlowWeaveIsFollowedByTheCellAndGainsLittle) {
  // At 1 Hz the cell turns toward each field direction in turn: far below the fast weave.
  const double slow = MeanSpeed(1.0);
  EXPECT_LT(slow, 0.75 * MeanSpeed(50.0));
  EXPECT_LT(slow, 0.75 * 1600e-6);
}

TEST(Chattering, TheWeaveViolatesTheDefaultRateLimit) {
  Scenario s;
  s.start = {0, 0, 0};
  s.waypoints.push_back({Eigen::Vector2d(5e-3, 0), 100e-6, std::nullopt, 0.3});
  const VerificationReport r = VerifySchedule(s, Weave(50.0, 4.0));
  ASSERT_FALSE(r.violations.empty());
  EXPECT_EQ(r.violations[0].kind, Violation::Kind::kRate);
  EXPECT_TRUE(std::isinf(r.peak_rate));
}

}  // namespace
}  // namespace galvaplan::model
