#include "galvaplan/model/cell_parameters.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

namespace galvaplan::model {
namespace {

constexpr double kPi = std::numbers::pi;

TEST(CellParameters, DefaultsAreTableOne) {
  const CellParameters p = CellParameters::TableOne();
  EXPECT_DOUBLE_EQ(2.0 * p.half_length, 100e-6);
  EXPECT_DOUBLE_EQ(2.0 * p.half_width, 25e-6);
  EXPECT_DOUBLE_EQ(p.boundary_offset, 10e-6);
  EXPECT_DOUBLE_EQ(p.viscosity, 1.00e-3);
  EXPECT_DOUBLE_EQ(p.density, 1000.0);
  EXPECT_DOUBLE_EQ(p.beta, 2.00e-3);
  EXPECT_DOUBLE_EQ(p.f0n, 4.71e-6);
  EXPECT_DOUBLE_EQ(p.delta, 7.5);
  EXPECT_TRUE(p.IsValid());
}

TEST(CellParameters, DerivedCoefficientsMatchSection25) {
  const CellParameters p;
  // Hand arithmetic with Table 1 (L = 50 µm, R = 12.5 µm):
  //   V = 4π·50e-6·(12.5e-6)²/3 = 3.27249e-14 m³, M = 1000 V = 3.27249e-11 kg,
  //   D = 6π·1e-3·12.5e-6 = 2.35619e-7 N·s/m, D' = 7.5π·1e-3·(50e-6)³ = 2.94524e-15 N·m·s,
  //   I = π M (R² + L²)/5 = π·3.27249e-11·2.65625e-9/5 = 5.46171e-20 kg·m².
  constexpr double kSixFigures = 1e-5;  // the hand values above carry six significant figures
  EXPECT_NEAR(p.Volume() / 3.27249e-14, 1.0, kSixFigures);
  EXPECT_NEAR(p.Mass() / 3.27249e-11, 1.0, kSixFigures);
  EXPECT_NEAR(p.TranslationalDrag() / 2.35619e-7, 1.0, kSixFigures);
  EXPECT_NEAR(p.RotationalDrag() / 2.94524e-15, 1.0, kSixFigures);
  EXPECT_NEAR(p.MomentOfInertia() / 5.46171e-20, 1.0, kSixFigures);
  // docs/architecture.md, model facts: M/D ≈ 0.14 ms and I/D' ≈ 19 µs (two significant figures).
  EXPECT_NEAR(p.TranslationalRelaxationTime(), 0.14e-3, 0.005e-3);
  EXPECT_NEAR(p.RotationalRelaxationTime(), 19e-6, 0.5e-6);
}

TEST(CellParameters, F0nFromRegularSpeedReproducesEquation12) {
  // Sec. 3.1: 400 µm/s gives f0n = 4.71e-6 N/m (three significant figures in the paper).
  const double f0n = F0nFromRegularSpeed(400e-6, CellParameters{});
  EXPECT_NEAR(f0n, 4.71e-6, 0.005e-6);
  // And back: the regular speed of that f0n is exactly 400 µm/s (Eq. 11 inverts Eq. 12).
  CellParameters p;
  p.f0n = f0n;
  EXPECT_NEAR(p.RegularSpeed(), 400e-6, 1e-12 * 400e-6 * 10);
  EXPECT_THROW(F0nFromRegularSpeed(-1.0, p), std::invalid_argument);
  EXPECT_THROW(F0nFromRegularSpeed(std::numeric_limits<double>::quiet_NaN(), p),
               std::invalid_argument);
}

struct InvalidCase {
  const char* label;
  void (*mutate)(CellParameters&);
  const char* expected_in_message;
};

class InvalidParameters : public ::testing::TestWithParam<InvalidCase> {};

TEST_P(InvalidParameters, AreRejectedWithMessageNamingTheParameter) {
  CellParameters p;
  GetParam().mutate(p);
  EXPECT_FALSE(p.IsValid());
  const std::string message = p.ValidationError();
  EXPECT_NE(message.find(GetParam().expected_in_message), std::string::npos) << message;
  try {
    p.Validate();
    FAIL() << "Validate() accepted " << GetParam().label;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(GetParam().expected_in_message), std::string::npos);
  }
}

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

INSTANTIATE_TEST_SUITE_P(
    Cases, InvalidParameters,
    ::testing::Values(
        InvalidCase{"LEqualsR", [](CellParameters& p) { p.boundary_offset = p.half_width; },
                    "boundary_offset (l)"},
        InvalidCase{"LAboveR", [](CellParameters& p) { p.boundary_offset = 20e-6; },
                    "boundary_offset (l)"},
        InvalidCase{"REqualsL", [](CellParameters& p) { p.half_width = p.half_length; },
                    "half_width (R)"},
        InvalidCase{"RAboveL", [](CellParameters& p) { p.half_width = 60e-6; }, "half_width (R)"},
        InvalidCase{"LZero", [](CellParameters& p) { p.boundary_offset = 0.0; },
                    "boundary_offset (l)"},
        InvalidCase{"LengthNaN", [](CellParameters& p) { p.half_length = kNaN; },
                    "half_length (L)"},
        InvalidCase{"WidthInfinite", [](CellParameters& p) { p.half_width = kInf; },
                    "half_width (R)"},
        InvalidCase{"ViscosityZero", [](CellParameters& p) { p.viscosity = 0.0; }, "viscosity"},
        InvalidCase{"DensityNegative", [](CellParameters& p) { p.density = -1.0; }, "density"},
        InvalidCase{"BetaNegative", [](CellParameters& p) { p.beta = -1e-3; }, "beta"},
        InvalidCase{"F0nNaN", [](CellParameters& p) { p.f0n = kNaN; }, "f0n"},
        InvalidCase{"DeltaZero", [](CellParameters& p) { p.delta = 0.0; }, "delta"}),
    [](const ::testing::TestParamInfo<InvalidCase>& param_info) {
      return std::string(param_info.param.label);
    });

TEST(CellParameters, ZeroBetaIsValid) {
  CellParameters p;
  p.beta = 0.0;
  EXPECT_TRUE(p.IsValid()) << p.ValidationError();
}

}  // namespace
}  // namespace galvaplan::model
