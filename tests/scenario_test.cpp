// Scenario files and the scenario API: defaults, units, and every kind of bad input.
#include "galvaplan/model/scenario.hpp"

#include <gtest/gtest.h>

#include <limits>
#include <numbers>

#include "galvaplan/model/scenario_reader.hpp"

namespace galvaplan::model {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

const char* kMinimal = R"(start: {x_um: 10, y_um: -20, heading_deg: 90}
waypoints:
  - {x_um: 1000, y_um: 0, radius_um: 25}
)";

TEST(ScenarioReader, AppliesTableOneAndFieldDefaults) {
  const Scenario s = ParseScenario(kMinimal, "min.yaml");
  EXPECT_DOUBLE_EQ(s.cell.half_length, CellParameters{}.half_length);
  EXPECT_DOUBLE_EQ(s.cell.f0n, 4.71e-6);
  EXPECT_NEAR(s.start.x, 10e-6, 1e-18);
  EXPECT_NEAR(s.start.y, -20e-6, 1e-18);
  EXPECT_NEAR(s.start.heading, 90 * kDeg, 1e-15);
  EXPECT_DOUBLE_EQ(s.field.max_magnitude, 500.0);
  EXPECT_DOUBLE_EQ(s.field.min_magnitude, 50.0);
  ASSERT_TRUE(s.field.max_rate.has_value());
  EXPECT_DOUBLE_EQ(*s.field.max_rate, 2500.0);  // 25 V/cm/s
  EXPECT_FALSE(s.chamber.has_value());
  EXPECT_EQ(s.objective, Objective::kMinTime);
  ASSERT_EQ(s.waypoints.size(), 1u);
  EXPECT_FALSE(s.waypoints[0].heading.has_value());
}

TEST(ScenarioReader, ReadsEveryKeyOfTheFormat) {
  const Scenario s = ParseScenario(R"(
cell: {length_um: 120, width_um: 30, boundary_offset_um: 8, viscosity_Pa_s: 2.0e-3,
       density_kg_per_m3: 1050, beta_m_per_V: 1.0e-3, f0n_N_per_m: 5.0e-6, delta: 6}
start: {x_um: 0, y_um: 0, heading_deg: 0}
field: {max_V_per_cm: 8, min_V_per_cm: 1, max_rate_V_per_cm_per_s: unlimited,
        allow_lethal_field: true}
chamber: {x_min_um: -3000, x_max_um: 3000, y_min_um: -2000, y_max_um: 2000}
obstacles:
  - {x_um: 800, y_um: 0, radius_um: 150}
waypoints:
  - {x_um: 1000, y_um: 800, radius_um: 25, heading_deg: 90, heading_tol_deg: 20}
objective: min_energy
max_duration_s: 30
)",
                                   "all.yaml");
  EXPECT_NEAR(s.cell.half_length, 60e-6, 1e-18);
  EXPECT_NEAR(s.cell.half_width, 15e-6, 1e-18);
  EXPECT_NEAR(s.cell.boundary_offset, 8e-6, 1e-18);
  EXPECT_DOUBLE_EQ(s.cell.delta, 6.0);
  EXPECT_DOUBLE_EQ(s.field.max_magnitude, 800.0);
  EXPECT_FALSE(s.field.max_rate.has_value());
  EXPECT_TRUE(s.field.allow_lethal_field);
  ASSERT_TRUE(s.chamber.has_value());
  EXPECT_NEAR(s.chamber->y_max, 2e-3, 1e-15);
  ASSERT_EQ(s.obstacles.size(), 1u);
  EXPECT_NEAR(s.obstacles[0].radius, 150e-6, 1e-18);
  ASSERT_TRUE(s.waypoints[0].heading.has_value());
  EXPECT_NEAR(*s.waypoints[0].heading, 90 * kDeg, 1e-15);
  EXPECT_NEAR(s.waypoints[0].heading_tolerance, 20 * kDeg, 1e-15);
  EXPECT_EQ(s.objective, Objective::kMinEnergy);
  EXPECT_DOUBLE_EQ(*s.max_duration, 30.0);
}

struct BadScenario {
  const char* name;
  std::string yaml;
  std::string expected;  // file:line: key — must appear in the message
};

class ScenarioErrors : public ::testing::TestWithParam<BadScenario> {};

TEST_P(ScenarioErrors, NameTheFileLineAndKey) {
  try {
    ParseScenario(GetParam().yaml, "bad.yaml");
    FAIL() << "accepted";
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find(GetParam().expected), std::string::npos) << e.what();
  }
}

#define START "start: {x_um: 0, y_um: 0, heading_deg: 0}\n"
#define WAYPOINT "waypoints:\n  - {x_um: 1000, y_um: 0, radius_um: 25}\n"

INSTANTIATE_TEST_SUITE_P(
    Yaml, ScenarioErrors,
    ::testing::Values(
        BadScenario{"SyntaxError", START "waypoints: [ {x_um: 1, \n", "bad.yaml:"},
        BadScenario{"QuotedNumber", START "waypoints: [{x_um: \"0\", y_um: 0}]\n",
                    "bad.yaml:2: waypoints[0].x_um: expected a number, got the string '0'"},
        BadScenario{"StrTaggedNumber", START "waypoints: [{x_um: !!str 0, y_um: 0}]\n",
                    "waypoints[0].x_um: expected a number, got the string '0'"},
        BadScenario{"SecondDocument", START WAYPOINT "---\nfoo: 1\n",
                    "bad.yaml:5: a second YAML document"},
        BadScenario{"EmptyLastItem", START "waypoints:\n  - \n",
                    "bad.yaml:3: waypoints[0]: expected a mapping"},
        BadScenario{"DeeplyNested",
                    "start: " + std::string(600, '[') + std::string(600, ']') + "\n",
                    "nested too deeply"},
        BadScenario{"LongValueTruncated",
                    START "waypoints: [{x_um: " + std::string(100000, 'x') + ", y_um: 0}]\n",
                    "got 'xxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxx...'"},
        BadScenario{"Empty", "", "empty scenario"},
        BadScenario{"UnknownTopKey", START WAYPOINT "objectve: min_time\n",
                    "bad.yaml:4: objectve: unknown key (did you mean 'objective'?)"},
        BadScenario{"UnknownNestedKey", START "waypoints:\n  - {x_um: 1, y_um: 2, raduis_um: 3}\n",
                    "bad.yaml:3: waypoints[0].raduis_um: unknown key (did you mean 'radius_um'?)"},
        BadScenario{"WrongType", START WAYPOINT "field: {max_V_per_cm: strong}\n",
                    "bad.yaml:4: field.max_V_per_cm: expected a number, got 'strong'"},
        BadScenario{"WrongContainer", START "waypoints: {x_um: 1}\n",
                    "bad.yaml:2: waypoints: expected a list"},
        BadScenario{"MissingStart", WAYPOINT, "start: missing required key"},
        BadScenario{"MissingStartKey", "start: {x_um: 0, heading_deg: 0}\n" WAYPOINT,
                    "bad.yaml:1: start.y_um: missing required key"},
        BadScenario{"MissingWaypoints", START, "waypoints: missing required key"},
        BadScenario{"NoWaypoints", START "waypoints: []\n",
                    "bad.yaml:2: waypoints: expected at least one"},
        BadScenario{"NaN", START "waypoints:\n  - {x_um: .nan, y_um: 0, radius_um: 25}\n",
                    "bad.yaml:3: waypoints[0].x_um: expected a finite number"},
        BadScenario{"Infinite", START WAYPOINT "max_duration_s: .inf\n",
                    "bad.yaml:4: max_duration_s: expected a finite number"},
        BadScenario{"Absurd", START "waypoints:\n  - {x_um: 1e300, y_um: 0, radius_um: 25}\n",
                    "bad.yaml:3: waypoints[0].x_um: expected a coordinate in um <="},
        BadScenario{"NegativeRadius", START "waypoints:\n  - {x_um: 10, y_um: 0, radius_um: -2}\n",
                    "bad.yaml:3: waypoints[0].radius_um: expected a radius in um > 0"},
        BadScenario{
            "OffsetNotBelowR", "cell: {boundary_offset_um: 13}\n" START WAYPOINT,
            "bad.yaml:1: cell.boundary_offset_um: the boundary offset l = 13 um must be smaller"},
        BadScenario{"WidthNotBelowLength", "cell: {width_um: 120}\n" START WAYPOINT,
                    "bad.yaml:1: cell.width_um: the width 120 um must be smaller than the length"},
        BadScenario{"MinAboveMax", START WAYPOINT "field: {max_V_per_cm: 2, min_V_per_cm: 3}\n",
                    "bad.yaml:4: field.min_V_per_cm: E_min = 3 V/cm is above E_max = 2 V/cm"},
        BadScenario{"Lethal", START WAYPOINT "field: {max_V_per_cm: 7}\n",
                    "bad.yaml:4: field.max_V_per_cm: E_max = 7 V/cm is above 6 V/cm"},
        BadScenario{"BadRate", START WAYPOINT "field: {max_rate_V_per_cm_per_s: fast}\n",
                    "bad.yaml:4: field.max_rate_V_per_cm_per_s: expected a positive number "
                    "(V/cm/s) or 'unlimited'"},
        BadScenario{"ZeroRate", START WAYPOINT "field: {max_rate_V_per_cm_per_s: 0}\n",
                    "bad.yaml:4: field.max_rate_V_per_cm_per_s: expected a rate"},
        BadScenario{"StartOutsideChamber",
                    "start: {x_um: -5000, y_um: 0, heading_deg: 0}\n" WAYPOINT
                    "chamber: {x_min_um: -3000, x_max_um: 3000, y_min_um: -3000, y_max_um: 3000}\n",
                    "bad.yaml:1: start: the start (-5000, 0) um is outside the chamber"},
        BadScenario{
            "WaypointOutsideChamber",
            START
            "chamber: {x_min_um: -300, x_max_um: 300, y_min_um: -300, y_max_um: 300}\n" WAYPOINT,
            "bad.yaml:4: waypoints[0]: the waypoint (1000, 0) um is outside the chamber"},
        BadScenario{"StartInObstacle",
                    START WAYPOINT "obstacles:\n  - {x_um: 10, y_um: 0, radius_um: 50}\n",
                    "bad.yaml:1: start: the start is inside obstacles[0]"},
        BadScenario{"WaypointInObstacle",
                    START WAYPOINT "obstacles:\n  - {x_um: 1000, y_um: 10, radius_um: 50}\n",
                    "bad.yaml:3: waypoints[0]: the waypoint's centre is inside obstacles[0]"},
        BadScenario{"BadObjective", START WAYPOINT "objective: fastest\n",
                    "bad.yaml:4: objective: expected min_time or min_energy, got 'fastest'"},
        BadScenario{"DuplicateKey", "start: {x_um: 0, x_um: 1, y_um: 0, heading_deg: 0}\n" WAYPOINT,
                    "bad.yaml:1: start.x_um: duplicate key"},
        BadScenario{"ToleranceWithoutHeading",
                    START "waypoints:\n  - {x_um: 10, y_um: 0, heading_tol_deg: 5}\n",
                    "bad.yaml:3: waypoints[0].heading_tol_deg: given without heading_deg"},
        BadScenario{"NotAMap", "- 1\n- 2\n", "bad.yaml:1: expected a mapping"},
        BadScenario{"BadBool", START WAYPOINT "field: {allow_lethal_field: maybe}\n",
                    "bad.yaml:4: field.allow_lethal_field: expected true or false"}),
    [](const ::testing::TestParamInfo<BadScenario>& param_info) {
      return std::string(param_info.param.name);
    });

TEST(Scenario, BuiltInCodeIsValidatedTheSameWay) {
  Scenario s;
  s.start = {0, 0, 0};
  EXPECT_THROW(s.Validate(), ScenarioError);  // no waypoints
  s.waypoints.push_back(Waypoint{Eigen::Vector2d(1e-3, 0), 25e-6, std::nullopt, 0.3});
  EXPECT_NO_THROW(s.Validate());
  s.field.min_magnitude = 600.0;
  try {
    s.Validate();
    FAIL();
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("field.min_V_per_cm"), std::string::npos) << e.what();
  }
  s.field.min_magnitude = 50.0;
  s.cell.boundary_offset = 20e-6;
  EXPECT_EQ(s.Problems().front().key, "cell.boundary_offset_um");
}

// A planned sway (set in code) is checked like the rest: a bad one names planned_sway.
TEST(Scenario, APlannedSwayIsValidated) {
  Scenario s = ParseScenario(kMinimal, "min.yaml");
  s.planned_sway = SwayParameters{};
  EXPECT_TRUE(s.Problems().empty());
  s.planned_sway->amplitude_x = 0.0;
  ASSERT_FALSE(s.Problems().empty());
  EXPECT_EQ(s.Problems().front().key, "planned_sway");
  s.planned_sway = SwayParameters{};
  s.planned_sway->phase = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(s.Validate(), ScenarioError);
  s.planned_sway->phase = 0.0;
  s.planned_sway->spiral = false;
  ASSERT_FALSE(s.Problems().empty());
  EXPECT_NE(s.Problems().front().message.find("spiral"), std::string::npos);
}

// A turn-rate bound (set in code) must be a share in (0, 1]; a bad one names turn_rate_fraction.
TEST(Scenario, ATurnRateFractionIsAShareOfThePeak) {
  Scenario s = ParseScenario(kMinimal, "min.yaml");
  for (double ok : {1.0, 0.5, 1e-3}) {
    s.turn_rate_fraction = ok;
    EXPECT_TRUE(s.Problems().empty()) << ok;
  }
  for (double bad : {0.0, -0.5, 1.5, std::numeric_limits<double>::quiet_NaN(),
                     std::numeric_limits<double>::infinity()}) {
    s.turn_rate_fraction = bad;
    ASSERT_FALSE(s.Problems().empty()) << bad;
    EXPECT_EQ(s.Problems().front().key, "turn_rate_fraction") << bad;
  }
}

TEST(Scenario, APlannedResponseLagAndTheStartsActingFieldAreChecked) {
  Scenario s = ParseScenario(kMinimal, "min.yaml");
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  constexpr double kInf = std::numeric_limits<double>::infinity();
  for (double ok : {0.0, 0.3, 100.0}) {
    s.planned_response_lag = ok;
    EXPECT_TRUE(s.Problems().empty()) << ok;
  }
  for (double bad : {-0.1, 100.5, kNaN, kInf}) {
    s.planned_response_lag = bad;
    ASSERT_FALSE(s.Problems().empty()) << bad;
    EXPECT_EQ(s.Problems().front().key, "planned_response_lag") << bad;
  }
  s.planned_response_lag = 0.3;
  // Without a start field the cell acts on nothing at first; with one, on it (the lag settled).
  EXPECT_EQ(s.StartActingField(), Eigen::Vector2d::Zero());
  s.start_field = Eigen::Vector2d(0.0, s.field.max_magnitude);
  EXPECT_EQ(s.StartActingField(), *s.start_field);
  s.start_acting_field = Eigen::Vector2d(0.5 * s.field.max_magnitude, 0.0);
  EXPECT_TRUE(s.Problems().empty());
  EXPECT_EQ(s.StartActingField(), *s.start_acting_field);
  for (const Eigen::Vector2d& bad :
       {Eigen::Vector2d(1.01 * s.field.max_magnitude, 0.0), Eigen::Vector2d(kNaN, 0.0)}) {
    s.start_acting_field = bad;
    ASSERT_FALSE(s.Problems().empty());
    EXPECT_EQ(s.Problems().front().key, "start_acting_field");
  }
}

TEST(ScenarioReader, MissingFileAndDirectoryAreNamed) {
  EXPECT_THROW(ReadScenarioFile("/nonexistent.yaml"), ScenarioError);
  EXPECT_THROW(ReadScenarioFile("/tmp"), ScenarioError);
}

}  // namespace
}  // namespace galvaplan::model
