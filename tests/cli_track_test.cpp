// End-to-end: `galvaplan track` — its outputs, the same bytes on any thread count, and bad input.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "cli_support.hpp"

namespace {

namespace fs = std::filesystem;

using galvaplan::testing::CliResult;
using galvaplan::testing::RunCli;

const std::string kExamples = std::string(GALVAPLAN_SOURCE_DIR) + "/examples";

class CliTrack : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() /
            ("galvaplan_cli_track_" + std::to_string(::getpid()) + "_" +
             ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(root_);
    fs::create_directories(root_);
  }
  void TearDown() override { fs::remove_all(root_); }
  std::string Path(const std::string& name) const { return (root_ / name).string(); }
  static std::string Read(const std::string& path) {
    std::ifstream in(path);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
  }
  fs::path root_;
};

TEST_F(CliTrack, WritesTheSummaryTrajectoriesAndPlot) {
  const CliResult r =
      RunCli("track " + kExamples + "/scenarios/turn90.yaml --controller open-loop " +
             "--cells 8 --seed 3 --out " + Path("run"));
  ASSERT_EQ(r.status, 0) << r.output;
  for (const char* f : {"summary.json", "trajectories.csv", "plot.png"})
    EXPECT_TRUE(fs::exists(Path("run") + "/" + f)) << f;
  const auto summary = nlohmann::json::parse(Read(Path("run") + "/summary.json"));
  for (const char* key :
       {"controller", "cells", "succeeded", "success_fraction", "success_ci95", "failures",
        "completion_time_s", "nominal_duration_s", "clipped_ticks", "update_time_us", "plant"}) {
    EXPECT_TRUE(summary.contains(key)) << key;
  }
  EXPECT_EQ(summary["controller"], "open-loop");
  EXPECT_EQ(summary["cells"], 8);
  const auto& f = summary["failures"];
  EXPECT_EQ(summary["succeeded"].get<int>() + f["missed_waypoint"].get<int>() +
                f["collision"].get<int>() + f["chamber"].get<int>() + f["timeout"].get<int>(),
            8);
  EXPECT_GT(summary["nominal_duration_s"].get<double>(), 0.5);
  EXPECT_EQ(summary["plant"]["camera_hz"], 100.0);  // the reference condition
  std::ifstream t(Path("run") + "/trajectories.csv");
  std::string header;
  std::getline(t, header);
  EXPECT_EQ(header, "cell,t_s,X_um,Y_um,phi_deg,Ex_V_per_cm,Ey_V_per_cm");
  // Nothing but the outputs is left in the directory.
  int files = 0;
  for (const auto& entry : fs::directory_iterator(Path("run"))) {
    (void)entry;
    ++files;
  }
  EXPECT_EQ(files, 3);
}

TEST_F(CliTrack, TheSameSeedWritesTheSameBytesOnOneAndTwoThreads) {
  const std::string args = "track " + kExamples +
                           "/scenarios/straight.yaml --controller point --cells 6 --no-plot "
                           "--threads ";
  ASSERT_EQ(RunCli(args + "1 --seed 9 --out " + Path("one")).status, 0);
  ASSERT_EQ(RunCli(args + "2 --seed 9 --out " + Path("two")).status, 0);
  EXPECT_EQ(Read(Path("one") + "/trajectories.csv"), Read(Path("two") + "/trajectories.csv"));
  auto a = nlohmann::json::parse(Read(Path("one") + "/summary.json"));
  auto b = nlohmann::json::parse(Read(Path("two") + "/summary.json"));
  for (auto* j : {&a, &b}) {  // measurements of the machine, not of the run
    j->erase("update_time_us");
    j->erase("wall_time_s");
  }
  EXPECT_EQ(a.dump(), b.dump());
  ASSERT_EQ(RunCli(args + "2 --seed 10 --out " + Path("other")).status, 0);
  EXPECT_NE(Read(Path("one") + "/trajectories.csv"), Read(Path("other") + "/trajectories.csv"));
}

TEST_F(CliTrack, PlantFlagsOverrideTheScenario) {
  const CliResult r = RunCli("track " + kExamples +
                             "/scenarios/straight.yaml --controller point --cells 2 --no-plot "
                             "--trajectory-every 0 --sway none --camera-hz 50 --out " +
                             Path("run"));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_FALSE(fs::exists(Path("run") + "/trajectories.csv"));
  const auto summary = nlohmann::json::parse(Read(Path("run") + "/summary.json"));
  EXPECT_EQ(summary["plant"]["sway"], "none");
  EXPECT_EQ(summary["plant"]["camera_hz"], 50.0);
}

TEST_F(CliTrack, TrackingAndRecedingHorizonRunAndReportBothPlans) {
  for (const char* controller : {"tracking", "receding-horizon"}) {
    const CliResult r = RunCli("track " + kExamples + "/scenarios/turn90.yaml --controller " +
                               controller + " --cells 2 --no-plot --trajectory-every 0 " +
                               "--replan-period-ms 200 --out " + Path(controller));
    ASSERT_EQ(r.status, 0) << r.output;
    EXPECT_NE(r.output.find("plan to track"), std::string::npos) << r.output;
    const auto summary = nlohmann::json::parse(Read(Path(controller) + "/summary.json"));
    EXPECT_EQ(summary["controller"], controller);
    // The tracked plan keeps a reserve, so it is longer than the nominal one.
    EXPECT_GT(summary["tracked_plan_duration_s"].get<double>(),
              summary["nominal_duration_s"].get<double>());
    EXPECT_EQ(summary["clipped_ticks"], 0);
  }
}

struct BadTrack {
  const char* name;
  const char* args;  // after "track <straight.yaml> "
  const char* expected;
};

class CliBadTrack : public CliTrack, public ::testing::WithParamInterface<BadTrack> {};

TEST_P(CliBadTrack, ExitsTwoNamesTheProblemAndWritesNothing) {
  const CliResult r = RunCli("track " + kExamples + "/scenarios/straight.yaml " + GetParam().args +
                             " --out " + Path("run"));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find(GetParam().expected), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(Path("run")));
}

INSTANTIATE_TEST_SUITE_P(
    Flags, CliBadTrack,
    ::testing::Values(BadTrack{"UnknownController", "--controller pid", "--controller must be"},
                      BadTrack{"ZeroCells", "--cells 0", "--cells must be in"},
                      BadTrack{"NegativeCamera", "--camera-hz -5", "plant.camera_hz (--camera-hz)"},
                      BadTrack{"NaNNoise", "--position-noise-um nan", "plant.position_noise_um"},
                      BadTrack{"CameraFasterThanElectrodes", "--camera-hz 2000",
                               "cannot be faster than the electrodes"},
                      BadTrack{"BadSway", "--sway spiral", "--sway must be paper or none"},
                      BadTrack{"ScheduleForPoint",
                               "--controller point --schedule " GALVAPLAN_SOURCE_DIR
                               "/examples/schedules/straight.csv",
                               "--schedule is for --controller open-loop, tracking or"},
                      BadTrack{"ZeroReplanPeriod",
                               "--controller receding-horizon "
                               "--replan-period-ms 0",
                               "--replan-period-ms must be in"},
                      BadTrack{"MissingSchedule",
                               "--controller open-loop --schedule /nonexistent.csv",
                               "/nonexistent.csv"}),
    [](const ::testing::TestParamInfo<BadTrack>& p) { return std::string(p.param.name); });

}  // namespace
