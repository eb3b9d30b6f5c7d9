// End-to-end tests of the `galvaplan` command: exit statuses, messages, and no partial output.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <chrono>
#include <cstdlib>
#include <thread>
#include <vector>

#include <sys/wait.h>
#include "cli_support.hpp"

#include <unistd.h>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

namespace {

namespace fs = std::filesystem;

using Result = galvaplan::testing::CliResult;
using galvaplan::testing::RunCli;

class CliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("galvaplan_cli_test_" + std::to_string(::getpid()) + "_" +
                                        galvaplan::testing::TestDirectoryName());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Out(const char* name) const { return (dir_ / name).string(); }
  bool DirectoryIsEmpty() const { return fs::is_empty(dir_); }
  fs::path dir_;
};

TEST_F(CliTest, ProfileWritesTheDocumentedColumns) {
  const Result r = RunCli("profile --field-V-per-cm 5 --out " + Out("p.csv"));
  ASSERT_EQ(r.status, 0) << r.output;
  std::ifstream in(Out("p.csv"));
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header, "phi_deg,torque_Nm,propulsion_N,potential_J");
  int rows = 0;
  std::string line, first, last;
  while (std::getline(in, line)) {
    if (rows == 0) first = line;
    last = line;
    ++rows;
  }
  EXPECT_EQ(rows, 361);  // −180° … 180° in 1° steps
  EXPECT_EQ(first.substr(0, 5), "-180,");
  EXPECT_EQ(last.substr(0, 4), "180,");
}

TEST_F(CliTest, HelpExitsZero) {
  EXPECT_EQ(RunCli("--help").status, 0);
  const Result r = RunCli("profile --help");
  EXPECT_EQ(r.status, 0);
  EXPECT_NE(r.output.find("--field-V-per-cm"), std::string::npos);
}

struct BadFlags {
  const char* name;
  const char* args;              // {out} is replaced by an output path
  const char* expected_message;  // must appear in the output
};

class CliBadFlags : public CliTest, public ::testing::WithParamInterface<BadFlags> {};

TEST_P(CliBadFlags, ExitTwoNameTheProblemAndWriteNothing) {
  std::string args = GetParam().args;
  const std::string out = Out("p.csv");
  if (const auto pos = args.find("{out}"); pos != std::string::npos) args.replace(pos, 5, out);
  const Result r = RunCli(args);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find(GetParam().expected_message), std::string::npos) << r.output;
  EXPECT_TRUE(DirectoryIsEmpty()) << "partial output left behind";
}

INSTANTIATE_TEST_SUITE_P(
    Profile, CliBadFlags,
    ::testing::Values(
        BadFlags{"NoSubcommand", "", "subcommand"},
        BadFlags{"UnknownSubcommand", "frobnicate", "frobnicate"},
        BadFlags{"UnknownFlag", "profile --field-V-per-cm 5 --out {out} --field 3", "--field"},
        BadFlags{"MissingField", "profile --out {out}", "--field-V-per-cm"},
        BadFlags{"MissingOut", "profile --field-V-per-cm 5", "--out"},
        BadFlags{"NotANumber", "profile --field-V-per-cm five --out {out}", "five"},
        BadFlags{"NaN", "profile --field-V-per-cm nan --out {out}", "finite"},
        BadFlags{"Infinite", "profile --field-V-per-cm inf --out {out}", "finite"},
        BadFlags{"Negative", "profile --field-V-per-cm -1 --out {out}", ">= 0"},
        BadFlags{"Lethal", "profile --field-V-per-cm 7 --out {out}", "--allow-lethal-field"},
        BadFlags{"Huge", "profile --field-V-per-cm 1e300 --allow-lethal-field --out {out}",
                 "absurd"},
        BadFlags{"StepNotDividing", "profile --field-V-per-cm 5 --step-deg 7 --out {out}",
                 "--step-deg"},
        BadFlags{"BadShape", "profile --field-V-per-cm 5 --boundary-offset-um 20 --out {out}",
                 "--boundary-offset-um"},
        BadFlags{"WidthAboveLength", "profile --field-V-per-cm 5 --width-um 200 --out {out}",
                 "--width-um"},
        BadFlags{"MissingDirectory", "profile --field-V-per-cm 5 --out {out}/missing/p.csv",
                 "cannot write"},
        BadFlags{"UTurnZeroField", "uturn --field-V-per-cm 0 --from-deg 165 --to-deg 15", "> 0"},
        BadFlags{"UTurnMissingFrom", "uturn --field-V-per-cm 5 --to-deg 15", "--from-deg"},
        BadFlags{"UTurnNaN", "uturn --field-V-per-cm 5 --from-deg nan --to-deg 15", "finite"},
        BadFlags{"UTurnBadShape",
                 "uturn --field-V-per-cm 5 --from-deg 165 --to-deg 15 --width-um 5",
                 "--boundary-offset-um"},
        BadFlags{"SimulateMissingScenario",
                 "simulate /nonexistent.yaml --schedule /nonexistent.csv --out {out}",
                 "/nonexistent.yaml: cannot open"},
        BadFlags{"SimulateBadModel", "simulate x.yaml --schedule y.csv --out {out} --model euler",
                 "--model"}),
    [](const ::testing::TestParamInfo<BadFlags>& param_info) {
      return std::string(param_info.param.name);
    });

TEST_F(CliTest, UTurnPrintsTheTimeAsJson) {
  const Result r = RunCli("uturn --field-V-per-cm 5 --from-deg 165 --to-deg 15");
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string key = "{\"uturn_time_s\":";
  ASSERT_EQ(r.output.substr(0, key.size()), key) << r.output;
  const double t = std::stod(r.output.substr(key.size()));
  EXPECT_NEAR(t, 1.5, 0.1);  // docs/architecture.md, model facts: U-turn ≈ 1.5 s at 5 V/cm
}

TEST_F(CliTest, UTurnThatNeverCompletesExitsOne) {
  const Result r = RunCli("uturn --field-V-per-cm 5 --from-deg 180 --to-deg 15 --max-time-s 3");
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("did not reach"), std::string::npos);
}

const std::string kExamples = std::string(GALVAPLAN_SOURCE_DIR) + "/examples";

TEST_F(CliTest, SimulateWritesTheTrajectory) {
  const Result r = RunCli("simulate " + kExamples + "/scenarios/straight.yaml --schedule " +
                          kExamples + "/schedules/straight.csv --out " + Out("t.csv"));
  ASSERT_EQ(r.status, 0) << r.output;
  std::ifstream in(Out("t.csv"));
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header.substr(0, 23), "t_s,X_um,Y_um,phi_deg,E");
  int rows = 0;
  for (std::string line; std::getline(in, line);)
    ++rows;
  EXPECT_EQ(rows, 201);  // 2 s at 100 Hz, both ends
}

struct BadSchedule {
  const char* name;
  const char* csv;
  const char* expected;
};

class CliBadSchedule : public CliTest, public ::testing::WithParamInterface<BadSchedule> {};

TEST_P(CliBadSchedule, SimulateExitsTwoNamingTheLine) {
  const fs::path input =
      fs::temp_directory_path() / ("galvaplan_bad_" + std::to_string(::getpid()) + ".csv");
  {
    std::ofstream f(input);
    f << GetParam().csv;
  }
  const Result r = RunCli("simulate " + kExamples + "/scenarios/straight.yaml --schedule " +
                          input.string() + " --out " + Out("t.csv"));
  fs::remove(input);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find(input.string() + GetParam().expected), std::string::npos) << r.output;
  EXPECT_TRUE(DirectoryIsEmpty());
}

INSTANTIATE_TEST_SUITE_P(
    Simulate, CliBadSchedule,
    ::testing::Values(BadSchedule{"Unsorted", "t_s,Ex_V_per_cm,Ey_V_per_cm\n0,1,0\n2,1,0\n1,1,0\n",
                                  ":4: time 1 s"},
                      BadSchedule{"NaN", "t_s,Ex_V_per_cm,Ey_V_per_cm\n0,1,0\n1,nan,0\n",
                                  ":3: column Ex_V_per_cm"},
                      BadSchedule{"MissingColumn", "t_s,Ex_V_per_cm,Ey_V_per_cm\n0,1\n",
                                  ":2: expected 3 columns"}),
    [](const ::testing::TestParamInfo<BadSchedule>& param_info) {
      return std::string(param_info.param.name);
    });

TEST_F(CliTest, SimulateRejectsABadScenarioNamingTheLine) {
  const fs::path input =
      dir_.parent_path() / ("galvaplan_bad_" + std::to_string(::getpid()) + ".yaml");
  {
    std::ofstream f(input);
    f << "start: {x_um: 0, y_um: 0, heading_deg: 0}\nwaypoints:\n  - {x_um: 1, y_um: 2, radius: "
         "3}\n";
  }
  const Result r = RunCli("simulate " + input.string() + " --schedule " + kExamples +
                          "/schedules/straight.csv --out " + Out("t.csv"));
  fs::remove(input);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find(":3: waypoints[0].radius: unknown key"), std::string::npos) << r.output;
  EXPECT_TRUE(DirectoryIsEmpty());
}

TEST_F(CliTest, ReproduceWritesDataAndPlotForEveryFigure) {
  for (const char* figure : {"5", "6", "7", "8", "9a", "9b", "10a", "10b", "12"}) {
    const Result r = RunCli(std::string("reproduce --figure ") + figure + " --out " + Out("figs"));
    ASSERT_EQ(r.status, 0) << figure << ": " << r.output;
    const std::string base = Out("figs") + "/fig" + figure;
    EXPECT_GT(fs::file_size(base + ".csv"), 100u) << figure;
    std::ifstream png(base + ".png", std::ios::binary);
    char magic[8] = {};
    png.read(magic, 8);
    EXPECT_EQ(std::string(magic + 1, 3), "PNG") << figure;
  }
  // Only the outputs: no temporaries left beside them.
  int files = 0;
  for (const auto& entry : fs::directory_iterator(Out("figs"))) {
    EXPECT_NE(entry.path().filename().string()[0], '.') << entry.path();
    ++files;
  }
  EXPECT_EQ(files, 18);
}

TEST_F(CliTest, ReproduceUnknownFigureExitsTwoAndWritesNothing) {
  const Result r = RunCli("reproduce --figure 11 --out " + Out("figs"));
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("--figure '11'"), std::string::npos) << r.output;
  EXPECT_TRUE(DirectoryIsEmpty());
}

}  // namespace

namespace {

// plan --no-plot writes the schedule, trajectory and summary, and no plot (the plot's Python
// process is most of a plan's wall time).
TEST_F(CliTest, PlanWithoutThePlotWritesTheRest) {
  const Result r =
      RunCli("plan " + kExamples + "/scenarios/turn90.yaml --no-plot --out " + Out("plan"));
  ASSERT_EQ(r.status, 0) << r.output;
  for (const char* f : {"schedule.csv", "trajectory.csv", "summary.json"})
    EXPECT_TRUE(std::filesystem::exists(Out("plan") + "/" + f)) << f;
  EXPECT_FALSE(std::filesystem::exists(Out("plan") + "/plot.png"));
  EXPECT_EQ(r.output.find("plot:"), std::string::npos) << r.output;
}

}  // namespace

namespace {

// Flags whose types alone accepted nonsense: each is refused before any work, exit 2.
INSTANTIATE_TEST_SUITE_P(
    Planning, CliBadFlags,
    ::testing::Values(
        BadFlags{"NegativeSeed",
                 "plan " GALVAPLAN_SOURCE_DIR
                 "/examples/scenarios/turn90.yaml --seed -1 --out {out}",
                 "--seed: must be an integer in [0, 18446744073709551615], got '-1'"},
        BadFlags{"HugeSeed",
                 "plan " GALVAPLAN_SOURCE_DIR
                 "/examples/scenarios/turn90.yaml --seed 99999999999999999999999 --out {out}",
                 "--seed: must be an integer"},
        BadFlags{"TrackSeed",
                 "track " GALVAPLAN_SOURCE_DIR
                 "/examples/scenarios/turn90.yaml --seed 1.5 --out {out}",
                 "--seed: must be an integer"},
        BadFlags{"ZeroIntervals",
                 "plan " GALVAPLAN_SOURCE_DIR
                 "/examples/scenarios/turn90.yaml --intervals-per-leg 0 --out {out}",
                 "--intervals-per-leg must be in [2, 5000], got 0"},
        BadFlags{"UnavailableLinearSolver",
                 "plan " GALVAPLAN_SOURCE_DIR
                 "/examples/scenarios/turn90.yaml --ipopt-option linear_solver=ma57 --out {out}",
                 "linear_solver = \"ma57\" is not available"}),
    [](const ::testing::TestParamInfo<BadFlags>& p) { return std::string(p.param.name); });

// `plan --out` naming an existing file is refused before planning: no report is printed.
TEST_F(CliTest, PlanChecksItsOutputBeforeTheWork) {
  const std::string file = Out("existing");
  std::ofstream(file) << "keep me\n";
  const Result r = RunCli("plan " + kExamples + "/scenarios/turn90.yaml --out " + file);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("exists and is not a directory"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("collocation: success"), std::string::npos) << r.output;
}

// An output that exists and is not a regular file is never replaced by one.
TEST_F(CliTest, OutputsNeverReplaceAFifo) {
  const std::string fifo = Out("fifo");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0644), 0);
  const Result r = RunCli("simulate " + kExamples + "/scenarios/straight.yaml --schedule " +
                          kExamples + "/schedules/straight.csv --out " + fifo);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("exists and is not a regular file"), std::string::npos) << r.output;
  EXPECT_TRUE(std::filesystem::is_fifo(fifo));
}

// An endless input is read up to 64 MiB, then refused naming the file.
TEST_F(CliTest, AnEndlessScheduleIsRefusedNamingIt) {
  const Result r = RunCli("verify " + kExamples + "/scenarios/straight.yaml --schedule /dev/zero");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("/dev/zero: larger than 64 MiB"), std::string::npos) << r.output;
}

}  // namespace

namespace {

// An interrupted plan (SIGINT or SIGTERM at 0.1-0.45 s: while planning, writing or plotting)
// leaves no temporary file and no directory it created.
TEST_F(CliTest, AnInterruptedPlanLeavesNoTemporaries) {
  for (const char* signal : {"INT", "TERM"}) {
    for (const char* delay : {"0.1", "0.25", "0.45"}) {
      const std::string dir = Out("interrupted");
      const std::string command = std::string("timeout -s ") + signal + " " + delay + " " +
                                  GALVAPLAN_CLI_PATH + " plan " + kExamples +
                                  "/scenarios/zigzag5.yaml --out " + dir + " > /dev/null 2>&1";
      (void)std::system(command.c_str());
      std::this_thread::sleep_for(std::chrono::milliseconds(300));  // a plotting child's exit
      std::vector<std::string> left;
      if (std::filesystem::exists(dir)) {
        for (const auto& e : std::filesystem::directory_iterator(dir)) {
          const std::string name = e.path().filename().string();
          if (name.find(".tmp.") != std::string::npos ||
              name.find(".scratch.") != std::string::npos)
            left.push_back(name);
        }
      }
      EXPECT_TRUE(left.empty()) << signal << " after " << delay << " s: " << left.front();
      std::filesystem::remove_all(dir);
    }
  }
}

}  // namespace
