// End-to-end: bad scenario files through every command that reads one (exit 2, the message
// names the file, line and key, nothing is written), and verify's exit statuses and reports.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>
#include "cli_support.hpp"

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

namespace {

namespace fs = std::filesystem;

using Result = galvaplan::testing::CliResult;
using galvaplan::testing::RunCli;

const std::string kExamples = std::string(GALVAPLAN_SOURCE_DIR) + "/examples";

class CliScenario : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() / ("galvaplan_cli_scenario_" + std::to_string(::getpid()) +
                                         "_" + galvaplan::testing::TestDirectoryName());
    for (char& c : name_ = root_.filename().string())
      c = c == '/' ? '_' : c;
    fs::remove_all(root_);
    fs::create_directories(root_ / "out");
  }
  void TearDown() override { fs::remove_all(root_); }
  std::string Write(const std::string& name, const std::string& text) {
    const fs::path p = root_ / name;
    std::ofstream(p) << text;
    return p.string();
  }
  bool OutputEmpty() const { return fs::is_empty(root_ / "out"); }
  std::string Out(const std::string& name) const { return (root_ / "out" / name).string(); }
  fs::path root_;
  std::string name_;
};

struct BadScenario {
  const char* name;
  const char* yaml;
  const char* expected;  // after "<file>:"
};

class CliBadScenario : public CliScenario, public ::testing::WithParamInterface<BadScenario> {};

TEST_P(CliBadScenario, EveryCommandExitsTwoNamesTheLineAndKeyAndWritesNothing) {
  const std::string file = Write("bad.yaml", GetParam().yaml);
  const std::string schedule = kExamples + "/schedules/straight.csv";
  for (const std::string& command :
       {"simulate " + file + " --schedule " + schedule + " --out " + Out("t.csv"),
        "verify " + file + " --schedule " + schedule + " --report " + Out("report"),
        "plan " + file + " --out " + Out("plan"),
        "track " + file + " --controller point --cells 2 --out " + Out("track")}) {
    const Result r = RunCli(command);
    EXPECT_EQ(r.status, 2) << command << "\n" << r.output;
    EXPECT_NE(r.output.find(file + ":" + GetParam().expected), std::string::npos) << command << "\n"
                                                                                  << r.output;
    EXPECT_TRUE(OutputEmpty()) << command;
  }
}

#define START "start: {x_um: 0, y_um: 0, heading_deg: 0}\n"
#define WAYPOINT "waypoints:\n  - {x_um: 1000, y_um: 0, radius_um: 25}\n"
#define CHAMBER "chamber: {x_min_um: -2000, x_max_um: 2000, y_min_um: -2000, y_max_um: 2000}\n"

INSTANTIATE_TEST_SUITE_P(
    Inputs, CliBadScenario,
    ::testing::Values(
        BadScenario{"SyntaxError", START "waypoints:\n  - {x_um: 1, y_um: 2\n",
                    "4: YAML syntax error"},
        BadScenario{"UnknownKeyTypo", START WAYPOINT "feild: {max_V_per_cm: 5}\n",
                    "4: feild: unknown key (did you mean 'field'?)"},
        BadScenario{"WrongType", START "waypoints:\n  - {x_um: far, y_um: 0}\n",
                    "3: waypoints[0].x_um: expected a number, got 'far'"},
        BadScenario{"MissingRequiredKey", "start: {x_um: 0, y_um: 0}\n" WAYPOINT,
                    "1: start.heading_deg: missing required key"},
        BadScenario{"NonFinite", START WAYPOINT "field: {max_V_per_cm: .nan}\n",
                    "4: field.max_V_per_cm: expected a finite number"},
        BadScenario{"AbsurdNumber",
                    START "waypoints:\n  - {x_um: 1000, y_um: 0, radius_um: 1e12}\n",
                    "3: waypoints[0].radius_um: expected a radius in um <="},
        BadScenario{"OffsetNotBelowHalfWidth", "cell: {boundary_offset_um: 12.5}\n" START WAYPOINT,
                    "1: cell.boundary_offset_um:"},
        BadScenario{"WidthNotBelowLength", "cell: {length_um: 20}\n" START WAYPOINT,
                    "1: cell.width_um:"},
        BadScenario{"MinAboveMax", START WAYPOINT "field: {max_V_per_cm: 1, min_V_per_cm: 2}\n",
                    "4: field.min_V_per_cm: E_min = 2 V/cm is above E_max = 1 V/cm"},
        BadScenario{"LethalWithoutOverride", START WAYPOINT "field: {max_V_per_cm: 6.5}\n",
                    "4: field.max_V_per_cm: E_max = 6.5 V/cm is above 6 V/cm"},
        BadScenario{"StartOutsideChamber",
                    "start: {x_um: 0, y_um: 2500, heading_deg: 0}\n" WAYPOINT CHAMBER,
                    "1: start: the start (0, 2500) um is outside the chamber"},
        BadScenario{"WaypointOutsideChamber",
                    START "waypoints:\n  - {x_um: 3000, y_um: 0, radius_um: 25}\n" CHAMBER,
                    "3: waypoints[0]: the waypoint (3000, 0) um is outside the chamber"},
        BadScenario{"StartInsideObstacle",
                    START WAYPOINT "obstacles:\n  - {x_um: 0, y_um: 20, radius_um: 30}\n",
                    "1: start: the start is inside obstacles[0]"},
        BadScenario{"WaypointInsideObstacle",
                    START WAYPOINT "obstacles:\n  - {x_um: 1000, y_um: 20, radius_um: 30}\n",
                    "3: waypoints[0]: the waypoint's centre is inside obstacles[0]"},
        BadScenario{"NoWaypoints", START "waypoints: []\n",
                    "2: waypoints: expected at least one waypoint"},
        BadScenario{"BadRateValue", START WAYPOINT "field: {max_rate_V_per_cm_per_s: -5}\n",
                    "4: field.max_rate_V_per_cm_per_s: expected a rate"},
        BadScenario{"PlantNegative", START WAYPOINT "plant: {camera_hz: -100}\n",
                    "4: plant.camera_hz: expected a rate in Hz > 0, got -100"},
        BadScenario{"PlantNaN", START WAYPOINT "plant:\n  sway: paper\n  position_noise_um: .nan\n",
                    "6: plant.position_noise_um: expected a finite number"},
        BadScenario{"PlantUnknownKey", START WAYPOINT "plant: {camera_fps: 100}\n",
                    "4: plant.camera_fps: unknown key"},
        BadScenario{"PlantBadSway", START WAYPOINT "plant: {sway: helix}\n",
                    "4: plant.sway: expected paper or none, got 'helix'"}),
    [](const ::testing::TestParamInfo<BadScenario>& param_info) {
      return std::string(param_info.param.name);
    });

TEST_F(CliScenario, VerifyPassesTheHandWrittenStraightSchedule) {
  const Result r = RunCli("verify " + kExamples + "/scenarios/straight.yaml --schedule " +
                          kExamples + "/schedules/straight.csv");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("verification passed: 1/1 waypoints"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("waypoint 0: reached at t = 1.21"), std::string::npos) << r.output;
}

TEST_F(CliScenario, VerifyFailsTheWrongScheduleWithTheRightReport) {
  const Result r = RunCli("verify " + kExamples + "/scenarios/straight.yaml --schedule " +
                          kExamples + "/schedules/straight_wrong.csv --report " + Out("rep"));
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("verification FAILED: 0/1"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("waypoint 0: NOT reached; closest approach"), std::string::npos);
  for (const char* f : {"schedule.csv", "trajectory.csv", "summary.json", "plot.png"}) {
    EXPECT_TRUE(fs::exists(Out("rep") + "/" + f)) << f;
  }
  std::ifstream summary(Out("rep") + "/summary.json");
  const std::string text((std::istreambuf_iterator<char>(summary)),
                         std::istreambuf_iterator<char>());
  for (const char* key : {"\"status\"", "\"method\"", "\"objective\"", "\"duration_s\"",
                          "\"solve_time_s\"", "\"iterations\"", "\"max_field_V_per_cm\"",
                          "\"waypoints\"", "\"miss_um\"", "\"verification\"", "\"max_miss_um\"",
                          "\"max_rate_V_per_cm_per_s\"", "\"peak_rate_V_per_cm_per_s\""}) {
    EXPECT_NE(text.find(key), std::string::npos) << key;
  }
}

TEST_F(CliScenario, VerifyReportsARateViolationAndHowToLiftIt) {
  const std::string step =
      Write("step.csv", "t_s,Ex_V_per_cm,Ey_V_per_cm\n0,5,0\n0.5,5,0\n0.5,4,0\n2.5,4,0\n");
  const Result strict =
      RunCli("verify " + kExamples + "/scenarios/straight.yaml --schedule " + step);
  EXPECT_EQ(strict.status, 1) << strict.output;
  EXPECT_NE(strict.output.find("a jump (two rows at t = 0.5 s)"), std::string::npos)
      << strict.output;
  EXPECT_NE(strict.output.find("set it to 'unlimited'"), std::string::npos);
  const std::string unlimited =
      Write("unlimited.yaml", START WAYPOINT "field: {max_rate_V_per_cm_per_s: unlimited}\n");
  const Result lax = RunCli("verify " + unlimited + " --schedule " + step);
  EXPECT_EQ(lax.status, 0) << lax.output;
}

TEST_F(CliScenario, PlanByCollocationWritesVerifiedOutputs) {
  const Result r = RunCli("plan " + kExamples +
                          "/scenarios/zigzag5.yaml --method collocation --out " + Out("plan"));
  ASSERT_EQ(r.status, 0) << r.output;
  for (const char* f : {"schedule.csv", "trajectory.csv", "summary.json", "plot.png"}) {
    EXPECT_TRUE(fs::exists(Out("plan") + "/" + f)) << f;
  }
  // The written schedule passes verify on its own.
  const Result v = RunCli("verify " + kExamples + "/scenarios/zigzag5.yaml --schedule " +
                          Out("plan") + "/schedule.csv");
  EXPECT_EQ(v.status, 0) << v.output;
}

TEST_F(CliScenario, PlanFailureExitsOneAndWritesNothing) {
  const std::string far =
      Write("far.yaml", START "waypoints:\n  - {x_um: 5000, y_um: 0}\nmax_duration_s: 1\n");
  const Result r = RunCli("plan " + far + " --out " + Out("plan"));
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_FALSE(fs::exists(Out("plan")));
}

// Two discs by the start, the first across its tightest turn toward the waypoint (that circle,
// radius 290 µm, passes 225 µm from the disc's centre): neither of collocation's guesses leads
// round them (the steering law runs into disc 0, Ipopt stops at its iteration limit from the
// straight legs), so the failure points to the planner —
// which does find a way here. Where the obstacles provably wall the waypoint off (the wall
// example closed up to the chamber) no method can, and there is no hint.
TEST_F(CliScenario, PlanFailureAmongObstaclesPointsToThePlanner) {
  const std::string tight =
      Write("tight.yaml", START
            "chamber: {x_min_um: -1000, x_max_um: 3500, y_min_um: -3000, y_max_um: 3000}\n"
            "obstacles:\n  - {x_um: 480, y_um: -410, radius_um: 253}\n"
            "  - {x_um: 810, y_um: -746, radius_um: 140}\n"
            "waypoints:\n  - {x_um: 1154, y_um: -1126, radius_um: 40}\nmax_duration_s: 20\n");
  const Result failed = RunCli("plan " + tight + " --out " + Out("tight"));
  EXPECT_EQ(failed.status, 1) << failed.output;
  EXPECT_NE(failed.output.find("hint: --method ompl+collocation"), std::string::npos)
      << failed.output;
  EXPECT_FALSE(fs::exists(Out("tight")));
  const Result planned =
      RunCli("plan " + tight + " --method ompl+collocation --out " + Out("tight"));
  EXPECT_EQ(planned.status, 0) << planned.output;

  std::string closed = kExamples + "/scenarios/wall.yaml";
  std::ifstream in(closed);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string disc = "  - {x_um: 1000, y_um: 480, radius_um: 250}\n";
  text.replace(text.find(disc), disc.size(),
               disc +
                   "  - {x_um: 1000, y_um: 960, radius_um: 250}\n"
                   "  - {x_um: 1000, y_um: 1440, radius_um: 250}\n");
  closed = Write("closed.yaml", text);
  const Result walled =
      RunCli("plan " + closed + " --ipopt-option max_iter=50 --out " + Out("closed"));
  EXPECT_EQ(walled.status, 1) << walled.output;
  EXPECT_NE(walled.output.find("cannot be reached"), std::string::npos) << walled.output;
  EXPECT_EQ(walled.output.find("hint:"), std::string::npos) << walled.output;
}

TEST_F(CliScenario, PlanWithOmplWritesAVerifiedScheduleOrFailsCleanly) {
  const Result ok = RunCli("plan " + kExamples +
                           "/scenarios/uturn.yaml --method ompl --seed 3 --out " + Out("plan"));
  ASSERT_EQ(ok.status, 0) << ok.output;
  for (const char* f : {"schedule.csv", "trajectory.csv", "summary.json", "plot.png"}) {
    EXPECT_TRUE(fs::exists(Out("plan") + "/" + f)) << f;
  }
  const Result verified = RunCli("verify " + kExamples + "/scenarios/uturn.yaml --schedule " +
                                 Out("plan") + "/schedule.csv");
  EXPECT_EQ(verified.status, 0) << verified.output;
  // A budget far too small for any leg: the job fails (exit 1) and writes nothing.
  const Result late =
      RunCli("plan " + kExamples +
             "/scenarios/zigzag5.yaml --method ompl --time-limit 1e-6 --out " + Out("late"));
  EXPECT_EQ(late.status, 1) << late.output;
  EXPECT_NE(late.output.find("no solution for leg 0"), std::string::npos) << late.output;
  EXPECT_FALSE(fs::exists(Out("late")));
  const Result bad =
      RunCli("plan " + kExamples + "/scenarios/zigzag5.yaml --method rrt --out " + Out("plan2"));
  EXPECT_EQ(bad.status, 2);
  EXPECT_NE(bad.output.find("--method"), std::string::npos);
  const Result bad_planner =
      RunCli("plan " + kExamples + "/scenarios/zigzag5.yaml --method ompl --planner prm --out " +
             Out("plan2"));
  EXPECT_EQ(bad_planner.status, 2);
  EXPECT_NE(bad_planner.output.find("--planner"), std::string::npos);
  const Result bad_guess =
      RunCli("plan " + kExamples + "/scenarios/zigzag5.yaml --guess curved --out " + Out("plan2"));
  EXPECT_EQ(bad_guess.status, 2);
  EXPECT_NE(bad_guess.output.find("--guess must be straight or steered"), std::string::npos)
      << bad_guess.output;
  EXPECT_FALSE(fs::exists(Out("plan2")));
}

TEST_F(CliScenario, PlanFromTheSteeredGuessWritesAVerifiedSchedule) {
  const std::string turn = kExamples + "/scenarios/turn90.yaml";
  const Result r = RunCli("plan " + turn + " --guess steered --out " + Out("steered"));
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(r.output.find("no steered guess"), std::string::npos) << r.output;
  const Result v = RunCli("verify " + turn + " --schedule " + Out("steered") + "/schedule.csv");
  EXPECT_EQ(v.status, 0) << v.output;
}

TEST_F(CliScenario, PlanPassesIpoptOptionsAndRejectsBadOnes) {
  const std::string straight = kExamples + "/scenarios/straight.yaml";
  // A valid option takes effect: one iteration is too few, the job fails and writes nothing.
  const Result few = RunCli("plan " + straight + " --ipopt-option max_iter=1 --out " + Out("few"));
  EXPECT_EQ(few.status, 1) << few.output;
  EXPECT_NE(few.output.find("iteration_limit"), std::string::npos) << few.output;
  EXPECT_FALSE(fs::exists(Out("few")));
  // Not NAME=VALUE, an unknown name, a value of the wrong type: exit 2, named, nothing written.
  for (const char* option : {"max_iter", "no_such_option=1", "max_iter=many"}) {
    const Result bad =
        RunCli("plan " + straight + " --ipopt-option " + option + " --out " + Out("bad"));
    EXPECT_EQ(bad.status, 2) << option << ": " << bad.output;
    EXPECT_NE(bad.output.find(std::string(option).substr(0, std::string(option).find('='))),
              std::string::npos)
        << bad.output;
    EXPECT_FALSE(fs::exists(Out("bad")));
  }
}

}  // namespace
