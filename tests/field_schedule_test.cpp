#include "galvaplan/model/field_schedule.hpp"

#include <gtest/gtest.h>

#include <limits>
#include <sstream>

namespace galvaplan::model {
namespace {

constexpr double kExact = 1e-12;  // linear interpolation of exact inputs: a few ulps

FieldSchedule Parse(const std::string& text) {
  return FieldSchedule::ParseCsv(text, "s.csv");
}

TEST(FieldSchedule, InterpolatesLinearlyAndHoldsEnds) {
  const FieldSchedule s = Parse("t_s,Ex_V_per_cm,Ey_V_per_cm\n0,1,0\n2,3,-2\n");
  EXPECT_NEAR(s.FieldAt(-1.0).x(), 100.0, kExact);  // before the first row: first value
  EXPECT_NEAR(s.FieldAt(0.5).x(), 150.0, kExact);   // V/cm → V/m
  EXPECT_NEAR(s.FieldAt(0.5).y(), -50.0, kExact);
  EXPECT_NEAR(s.FieldAt(2.0).x(), 300.0, kExact);
  EXPECT_NEAR(s.FieldAt(10.0).y(), -200.0, kExact);  // after the last row: last value
  EXPECT_DOUBLE_EQ(s.Duration(), 2.0);
}

TEST(FieldSchedule, EqualTimesAreARightContinuousJump) {
  const FieldSchedule s = Parse("t_s,Ex_V_per_cm,Ey_V_per_cm\n0,5,0\n1,5,0\n1,-5,0\n2,-5,0\n");
  EXPECT_TRUE(s.HasJumps());
  EXPECT_NEAR(s.FieldAt(std::nextafter(1.0, 0.0)).x(), 500.0, kExact);
  EXPECT_NEAR(s.FieldAt(1.0).x(), -500.0, kExact);  // the second value holds from t on
  EXPECT_NEAR(s.FieldAt(1.5).x(), -500.0, kExact);
  EXPECT_EQ(s.Breakpoints(), (std::vector<double>{0.0, 1.0, 2.0}));
  // The left limit at the jump is the value before it; elsewhere it is the value.
  EXPECT_NEAR(s.LeftLimitAt(1.0).x(), 500.0, kExact);
  std::size_t hint = 0;
  EXPECT_NEAR(s.LeftLimitAt(1.0, &hint).x(), 500.0, kExact);
  EXPECT_NEAR(s.LeftLimitAt(1.5, &hint).x(), -500.0, kExact);
  EXPECT_NEAR(s.LeftLimitAt(0.5).x(), 500.0, kExact);
}

// A UTF-8 byte-order mark before the header (some editors write one) is not part of it.
TEST(FieldSchedule, AByteOrderMarkBeforeTheHeaderIsAccepted) {
  const FieldSchedule s =
      FieldSchedule::ParseCsv("\xEF\xBB\xBFt_s,Ex_V_per_cm,Ey_V_per_cm\n0,1,0\n1,2,0\n", "bom.csv");
  ASSERT_EQ(s.rows().size(), 2u);
  EXPECT_DOUBLE_EQ(s.rows()[1].field.x(), 200.0);
}

TEST(FieldSchedule, HintGivesTheSameValuesAsNoHint) {
  std::vector<FieldSchedule::Row> rows;
  for (int i = 0; i <= 100; ++i)
    rows.push_back({0.01 * i, FieldVector(i % 7, -(i % 3))});
  const FieldSchedule s(rows);
  std::size_t hint = 0;
  for (double t = -0.1; t < 1.2; t += 0.0037) {
    EXPECT_EQ(s.FieldAt(t, &hint), s.FieldAt(t)) << t;
  }
  hint = 90;  // a stale hint ahead of t must not matter
  EXPECT_EQ(s.FieldAt(0.05, &hint), s.FieldAt(0.05));
}

TEST(FieldSchedule, WriteThenReadRoundTrips) {
  const FieldSchedule s(
      {{0.0, FieldVector(123.456, -7.0)}, {0.3, FieldVector(1.0, 2.0)}, {0.3, FieldVector(0, 0)}});
  std::ostringstream out;
  s.WriteCsv(out);
  const FieldSchedule back = Parse(out.str());
  ASSERT_EQ(back.rows().size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(back.rows()[i].time, s.rows()[i].time);
    EXPECT_NEAR(back.rows()[i].field.x(), s.rows()[i].field.x(), 1e-13 * 123.456);
    EXPECT_NEAR(back.rows()[i].field.y(), s.rows()[i].field.y(), 1e-13 * 7.0);
  }
}

TEST(FieldSchedule, AcceptsWhitespaceCrLfAndPlusSigns) {
  const FieldSchedule s = Parse("t_s, Ex_V_per_cm, Ey_V_per_cm\r\n0, +1.5 ,0\r\n\r\n");
  EXPECT_NEAR(s.FieldAt(0).x(), 150.0, kExact);
}

struct BadCsv {
  const char* name;
  const char* text;
  const char* expected;  // must appear in the message
};

class ScheduleErrors : public ::testing::TestWithParam<BadCsv> {};

TEST_P(ScheduleErrors, NameTheLineAndTheProblem) {
  try {
    Parse(GetParam().text);
    FAIL() << "accepted";
  } catch (const ScheduleError& e) {
    EXPECT_NE(std::string(e.what()).find(GetParam().expected), std::string::npos) << e.what();
  }
}

INSTANTIATE_TEST_SUITE_P(
    Csv, ScheduleErrors,
    ::testing::Values(
        BadCsv{"Empty", "", "empty file"},
        BadCsv{"WrongHeader", "time,Ex,Ey\n0,1,1\n", "s.csv:1: expected the header"},
        BadCsv{"NoRows", "t_s,Ex_V_per_cm,Ey_V_per_cm\n", "no rows"},
        BadCsv{"Unsorted", "t_s,Ex_V_per_cm,Ey_V_per_cm\n0,1,0\n2,1,0\n1,1,0\n",
               "s.csv:4: time 1 s is before"},
        BadCsv{"NaN", "t_s,Ex_V_per_cm,Ey_V_per_cm\n0,1,0\n1,nan,0\n",
               "s.csv:3: column Ex_V_per_cm"},
        BadCsv{"Infinite", "t_s,Ex_V_per_cm,Ey_V_per_cm\n0,1,inf\n", "s.csv:2: column Ey_V_per_cm"},
        BadCsv{"MissingColumn", "t_s,Ex_V_per_cm,Ey_V_per_cm\n0,1,0\n1,2\n",
               "s.csv:3: expected 3 columns"},
        BadCsv{"ExtraColumn", "t_s,Ex_V_per_cm,Ey_V_per_cm\n0,1,0,4\n", "s.csv:2: expected 3"},
        BadCsv{"NotANumber", "t_s,Ex_V_per_cm,Ey_V_per_cm\n0,abc,0\n", "'abc' is not a number"},
        BadCsv{"TrailingJunk", "t_s,Ex_V_per_cm,Ey_V_per_cm\n0,1x,0\n", "'1x' is not a number"},
        BadCsv{"NotFromZero", "t_s,Ex_V_per_cm,Ey_V_per_cm\n0.5,1,0\n", "s.csv:2: the first time"},
        BadCsv{"ThreeEqualTimes", "t_s,Ex_V_per_cm,Ey_V_per_cm\n0,1,0\n1,1,0\n1,2,0\n1,3,0\n",
               "s.csv:5: three rows"},
        BadCsv{"Absurd", "t_s,Ex_V_per_cm,Ey_V_per_cm\n0,1e300,0\n",
               "s.csv:2: Ex_V_per_cm 1e+300 is outside [-10000, 10000] V/cm"},
        BadCsv{"FiniteButBeyondDouble", "t_s,Ex_V_per_cm,Ey_V_per_cm\n0,0,-1e308\n",
               "s.csv:2: Ey_V_per_cm -1e+308 is outside"},
        BadCsv{"HugeTime", "t_s,Ex_V_per_cm,Ey_V_per_cm\n0,1,0\n1e300,1,0\n", "s.csv:3: time"}),
    [](const ::testing::TestParamInfo<BadCsv>& param_info) {
      return std::string(param_info.param.name);
    });

TEST(FieldSchedule, MissingFileIsNamed) {
  try {
    FieldSchedule::ReadCsv("/nonexistent/schedule.csv");
    FAIL();
  } catch (const ScheduleError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/schedule.csv"), std::string::npos);
  }
}

TEST(FieldSchedule, RowsConstructorValidates) {
  EXPECT_THROW(FieldSchedule({{0.0, FieldVector(1, 0)}, {-1.0, FieldVector(1, 0)}}), ScheduleError);
  EXPECT_THROW(FieldSchedule({{0.0, FieldVector(std::numeric_limits<double>::quiet_NaN(), 0)}}),
               ScheduleError);
}

}  // namespace
}  // namespace galvaplan::model
