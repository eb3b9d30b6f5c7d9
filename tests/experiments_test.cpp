// U-turn times (Sec. 3.6–3.7, Figs. 9–10): the trends the paper reports.
#include "galvaplan/model/experiments.hpp"

#include <gtest/gtest.h>

#include <numbers>

namespace galvaplan::model {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

double UTurn(const CellParameters& p, double field_v_per_cm, double from_deg) {
  const auto t = UTurnTime(p, 100.0 * field_v_per_cm, from_deg * kDeg, 15 * kDeg);
  EXPECT_TRUE(t.has_value());
  return t.value_or(0.0);
}

TEST(UTurnTime, AtTheDefaultsIsAboutOneAndAHalfSeconds) {
  // docs/architecture.md, model facts: "U-turn ≈ 1.5 s at 5 V/cm" (165° → 15°, Table 1).
  EXPECT_NEAR(UTurn(CellParameters{}, 5.0, 165.0), 1.5, 0.1);
}

TEST(UTurnTime, FallsWithFieldMagnitude) {  // Fig. 9a
  double previous = 1e9;
  for (double e = 0.5; e <= 6.0; e += 0.5) {
    const double t = UTurn(CellParameters{}, e, 165.0);
    EXPECT_LT(t, previous) << e;
    previous = t;
  }
}

TEST(UTurnTime, FallsWithSmallerInitialAngle) {  // Fig. 9b
  double previous = 1e9;
  for (double a = 175.0; a >= 30.0; a -= 5.0) {
    const double t = UTurn(CellParameters{}, 5.0, a);
    EXPECT_LT(t, previous) << a;
    previous = t;
  }
}

TEST(UTurnTime, RisesWithLength) {  // Fig. 10a, R = 12.5 µm
  double previous = 0.0;
  for (double half_length_um = 15.0; half_length_um <= 100.0; half_length_um += 5.0) {
    CellParameters p;
    p.half_length = half_length_um * 1e-6;
    const double t = UTurn(p, 5.0, 165.0);
    EXPECT_GT(t, previous) << half_length_um;
    previous = t;
  }
}

TEST(UTurnTime, FallsWithWidth) {  // Fig. 10b, L = 50 µm
  double previous = 1e9;
  for (double half_width_um = 11.0; half_width_um <= 45.0; half_width_um += 2.0) {
    CellParameters p;
    p.half_width = half_width_um * 1e-6;
    const double t = UTurn(p, 5.0, 165.0);
    EXPECT_LT(t, previous) << half_width_um;
    previous = t;
  }
}

TEST(UTurnTime, FromTheEquilibriumNeverTurns) {
  EXPECT_FALSE(
      UTurnTime(CellParameters{}, 500.0, std::numbers::pi, 15 * kDeg, UTurnOptions{10.0, {}})
          .has_value());
  EXPECT_THROW(UTurnTime(CellParameters{}, 0.0, 1.0, 0.2), std::invalid_argument);
}

}  // namespace
}  // namespace galvaplan::model
