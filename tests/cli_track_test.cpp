// End-to-end: `galvaplan track` — its outputs, the same bytes on any thread count, and bad input.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "cli_support.hpp"
#include "galvaplan/model/plant.hpp"
#include "galvaplan/model/scenario_reader.hpp"

namespace {

namespace fs = std::filesystem;

using galvaplan::testing::CliResult;
using galvaplan::testing::RunCli;

const std::string kExamples = std::string(GALVAPLAN_SOURCE_DIR) + "/examples";

class CliTrack : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() / ("galvaplan_cli_track_" + std::to_string(::getpid()) + "_" +
                                         galvaplan::testing::TestDirectoryName());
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
  // trajectories.csv of `example` under `controller` with `flags` (each followed by a space;
  // one cell unless they say otherwise), every 10th tick, written into DIR `name`.
  std::string Trajectories(const std::string& example, const std::string& controller,
                           const std::string& flags, const std::string& name) {
    const CliResult r =
        RunCli("track " + kExamples + "/scenarios/" + example + ".yaml --controller " + controller +
               " --no-plot --trajectory-every 10 " +
               (flags.find("--cells") == std::string::npos ? "--cells 1 " : "") + flags + "--out " +
               Path(name));
    EXPECT_EQ(r.status, 0) << r.output;
    return Read(Path(name) + "/trajectories.csv");
  }
  fs::path root_;
};

TEST_F(CliTrack, WritesTheSummaryTrajectoriesAndPlot) {
  const CliResult r =
      RunCli("track " + kExamples + "/scenarios/turn90.yaml --controller open-loop " +
             "--cells 8 --seed 3 --out " + Path("run"));
  ASSERT_EQ(r.status, 0) << r.output;
  for (const char* f : {"summary.json", "cells.csv", "trajectories.csv", "plot.png"})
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
  EXPECT_EQ(files, 4);
}

TEST_F(CliTrack, TheSameSeedWritesTheSameBytesOnOneAndTwoThreads) {
  const std::string args = "track " + kExamples +
                           "/scenarios/straight.yaml --controller point --cells 6 --no-plot "
                           "--threads ";
  ASSERT_EQ(RunCli(args + "1 --seed 9 --out " + Path("one")).status, 0);
  ASSERT_EQ(RunCli(args + "2 --seed 9 --out " + Path("two")).status, 0);
  EXPECT_EQ(Read(Path("one") + "/trajectories.csv"), Read(Path("two") + "/trajectories.csv"));
  EXPECT_EQ(Read(Path("one") + "/cells.csv"), Read(Path("two") + "/cells.csv"));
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

// --plan-with-lag plans the tracked plan through the plant's response lag: it says so, and the
// plan is longer than the one made without the lag (the field is felt late).
TEST_F(CliTrack, PlansThroughTheLagWhenAsked) {
  double duration[2] = {0.0, 0.0};
  for (int with = 0; with < 2; ++with) {
    const std::string dir = Path(with ? "lagged" : "prompt");
    const CliResult r = RunCli("track " + kExamples +
                               "/scenarios/turn90.yaml --controller tracking --cells 2 --no-plot "
                               "--trajectory-every 0 --response-lag-ms 100 " +
                               (with ? "--plan-with-lag " : "") + "--out " + dir);
    ASSERT_EQ(r.status, 0) << r.output;
    EXPECT_EQ(r.output.find("through the 100 ms lag") != std::string::npos, with == 1) << r.output;
    duration[with] =
        nlohmann::json::parse(Read(dir + "/summary.json"))["tracked_plan_duration_s"].get<double>();
  }
  EXPECT_GT(duration[1], duration[0]);
}

// The lag's two controller flags reach the controllers: the tracker's LQR changes its
// commands, and the re-planner's requests from the command wait for a field inside the plans'
// bounds where those from the acting field do not.
TEST_F(CliTrack, TheLagFlagsReachTheControllers) {
  // One straight cell through a 300 ms lag under `controller` with `flags`, into DIR `name`.
  const auto run = [&](const std::string& controller, const std::string& flags,
                       const std::string& name) {
    const CliResult r =
        RunCli("track " + kExamples + "/scenarios/straight.yaml --controller " + controller +
               " --cells 1 --no-plot --response-lag-ms 300 " + flags + "--out " + Path(name));
    EXPECT_EQ(r.status, 0) << r.output;
    return Path(name);
  };
  EXPECT_NE(
      Read(run("tracking", "", "lag_aware_lqr") + "/trajectories.csv"),
      Read(run("tracking", "--no-lag-aware-feedback ", "lag_free_lqr") + "/trajectories.csv"));
  const auto deferred = [&](const std::string& dir) {
    return nlohmann::json::parse(Read(dir + "/summary.json"))["controller_counts"]["deferred"]
        .get<long>();
  };
  EXPECT_GT(deferred(run("receding-horizon", "--trajectory-every 0 --replan-from-commanded-field ",
                         "from_command")),
            deferred(run("receding-horizon", "--trajectory-every 0 ", "from_acting")));
}

// --field-side reaches both trackers. Inside the re-planner: turn90's first cell starts with its
// axis 55° below the plan's heading, the plan's first field behind it, and re-plans from there
// keep the field behind the axis — followed there by default, swung round to the front with
// `ahead` (or --field-ahead-only). The tracker alone aims ahead by default, and the U-turn's
// first cell runs otherwise on the plan's side. The two flags contradicting is an error.
TEST_F(CliTrack, TheFieldSideFlagReachesTheController) {
  const auto run = [&](const std::string& example, const std::string& controller,
                       const std::string& flags, const std::string& name) {
    return Trajectories(example, controller, flags, name);
  };
  // Compared, not printed: the files are some hundred rows.
  const std::string replanned = run("turn90", "receding-horizon", "", "rh_default");
  EXPECT_TRUE(replanned == run("turn90", "receding-horizon", "--field-side plan ", "rh_plan"));
  const std::string ahead = run("turn90", "receding-horizon", "--field-ahead-only ", "rh_ahead");
  EXPECT_FALSE(replanned == ahead);
  EXPECT_TRUE(ahead == run("turn90", "receding-horizon", "--field-side ahead ", "rh_ahead2"));
  const std::string tracked = run("uturn", "tracking", "", "tr_default");
  EXPECT_TRUE(tracked == run("uturn", "tracking", "--field-side ahead ", "tr_ahead"));
  EXPECT_FALSE(tracked == run("uturn", "tracking", "--field-side plan ", "tr_plan"));
  for (const std::string flags : {"--field-side behind", "--field-side plan --field-ahead-only"}) {
    const CliResult bad =
        RunCli("track " + kExamples + "/scenarios/uturn.yaml --controller tracking --cells 1 " +
               flags + " --out " + Path("bad"));
    EXPECT_EQ(bad.status, 2) << flags;
    EXPECT_NE(bad.output.find("--field-side"), std::string::npos) << bad.output;
    EXPECT_FALSE(fs::exists(Path("bad") + "/summary.json")) << flags;
  }
}

// --first-cell runs the seed's cells from that one on: one cell from cell 2 writes cell 2's
// rows of a three-cell run, numbered 2, and summary.json records where the run started.
TEST_F(CliTrack, TheFirstCellFlagRunsOneCellOfALargerRunAgain) {
  const auto rows_of_cell = [](const std::string& csv, const std::string& cell) {
    std::istringstream in(csv);
    std::string line, rows;
    std::getline(in, line);
    while (std::getline(in, line)) {
      if (line.rfind(cell + ",", 0) == 0) rows += line + "\n";
    }
    return rows;
  };
  const std::string three = Trajectories("straight", "point", "--cells 3 ", "three");
  const std::string alone = Trajectories("straight", "point", "--first-cell 2 ", "alone");
  EXPECT_FALSE(rows_of_cell(three, "2").empty());
  EXPECT_TRUE(rows_of_cell(three, "2") == rows_of_cell(alone, "2"));
  EXPECT_TRUE(rows_of_cell(alone, "0").empty());
  EXPECT_EQ(rows_of_cell(Read(Path("three") + "/cells.csv"), "2"),
            rows_of_cell(Read(Path("alone") + "/cells.csv"), "2"));
  EXPECT_EQ(nlohmann::json::parse(Read(Path("alone") + "/summary.json"))["first_cell"], 2);
}

// The judge's margin reaches the tracker inside the re-planner, whose default is 3 σ: the
// zigzag's first cell with the default writes what it writes with --judge-margin-sigmas 3, and
// with 0 its judge passes a waypoint sooner and the rest of the run differs.
TEST_F(CliTrack, TheJudgeMarginFlagReachesTheController) {
  const auto run = [&](const std::string& flags, const std::string& name) {
    return Trajectories("zigzag5", "receding-horizon", flags, name);
  };
  const std::string by_default = run("", "default");
  EXPECT_TRUE(by_default == run("--judge-margin-sigmas 3 ", "three"));
  EXPECT_FALSE(by_default == run("--judge-margin-sigmas 0 ", "none"));
}

// straight's first cell, blind for its first 10 ms: the tracker's default is the plan's own
// field, --blind-field route aims it along the route; another value is refused, naming the flag.
TEST_F(CliTrack, TheBlindFieldFlagReachesTheController) {
  const auto first_field = [&](const std::string& flags, const std::string& name) {
    const CliResult r = RunCli("track " + kExamples +
                               "/scenarios/straight.yaml --controller tracking --cells 1 "
                               "--no-plot --trajectory-every 1000 " +
                               flags + "--out " + Path(name));
    EXPECT_EQ(r.status, 0) << r.output;
    std::istringstream in(Read(Path(name) + "/trajectories.csv"));
    std::string header, row;
    std::getline(in, header);
    std::getline(in, row);
    return row.substr(row.find(',', row.find(',') + 1));  // from X_um on: the pose and field
  };
  EXPECT_EQ(first_field("", "default"), first_field("--blind-field plan ", "plan"));
  EXPECT_NE(first_field("--blind-field route ", "route"), first_field("", "default"));
  const CliResult bad = RunCli("track " + kExamples +
                               "/scenarios/straight.yaml --controller tracking --cells 1 "
                               "--blind-field ahead --out " +
                               Path("bad"));
  EXPECT_NE(bad.status, 0);
  EXPECT_NE(bad.output.find("--blind-field"), std::string::npos) << bad.output;
}

// cells.csv: one row per cell, in order, with how it ended (the summary's counts) and what the
// plant drew for it — against the model's own draws (DrawPlantCell) for the same seed.
TEST_F(CliTrack, TheCellsFileSaysHowEachCellEndedAndWhatItWas) {
  const std::string scenario_file = kExamples + "/scenarios/turn90.yaml";
  const int kCells = 6;
  const CliResult r = RunCli("track " + scenario_file +
                             " --controller open-loop --cells 6 --seed 4 --no-plot "
                             "--trajectory-every 0 --out " +
                             Path("run"));
  ASSERT_EQ(r.status, 0) << r.output;
  std::istringstream in(Read(Path("run") + "/cells.csv"));
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line,
            "cell,outcome,time_s,waypoints_reached,clipped_ticks,start_x_um,start_y_um,"
            "start_heading_deg,sway_phase_deg,sway_omega_rad_per_s,sway_amplitude,beta_factor,"
            "f0n_factor,length_factor,width_factor");
  const galvaplan::model::Scenario scenario = galvaplan::model::ReadScenarioFile(scenario_file);
  std::map<std::string, int> outcomes;
  int rows = 0;
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream ls(line);
    for (std::string v; std::getline(ls, v, ',');)
      f.push_back(v);
    ASSERT_EQ(f.size(), 15u) << line;
    EXPECT_EQ(std::stoi(f[0]), rows);
    ++outcomes[f[1]];
    const galvaplan::model::PlantCell c = galvaplan::model::DrawPlantCell(scenario, 4, rows);
    // Printed to 6 decimals (µm, degrees) or 8 significant digits (factors).
    constexpr double kMicroTol = 1e-6, kFactorTol = 1e-7;
    EXPECT_NEAR(std::stod(f[5]), c.start.x * 1e6, kMicroTol);
    EXPECT_NEAR(std::stod(f[6]), c.start.y * 1e6, kMicroTol);
    EXPECT_NEAR(std::stod(f[7]), c.start.heading * 180.0 / M_PI, kMicroTol);
    EXPECT_NEAR(std::stod(f[8]), c.sway_parameters.phase * 180.0 / M_PI, kMicroTol);
    EXPECT_NEAR(std::stod(f[11]), c.cell.beta / scenario.cell.beta, kFactorTol);
    EXPECT_NEAR(std::stod(f[12]), c.cell.f0n / scenario.cell.f0n, kFactorTol);
    EXPECT_NEAR(std::stod(f[13]), c.cell.half_length / scenario.cell.half_length, kFactorTol);
    EXPECT_NEAR(std::stod(f[14]), c.cell.half_width / scenario.cell.half_width, kFactorTol);
    EXPECT_GT(std::stod(f[2]), 0.0);
    ++rows;
  }
  EXPECT_EQ(rows, kCells);
  const auto summary = nlohmann::json::parse(Read(Path("run") + "/summary.json"));
  EXPECT_EQ(outcomes["succeeded"], summary["succeeded"].get<int>());
  for (const char* failure : {"missed_waypoint", "collision", "chamber", "timeout"})
    EXPECT_EQ(outcomes[failure], summary["failures"][failure].get<int>()) << failure;
}

TEST_F(CliTrack, TrackingAndRecedingHorizonRunAndReportBothPlans) {
  for (const std::string controller : {"tracking", "receding-horizon"}) {
    // The tracker without its return to a missed waypoint, the re-planner without the other
    // side of an obstacle (the flags are taken).
    const std::string extra =
        controller == "tracking" ? "--no-return-to-missed " : "--no-other-side ";
    const CliResult r = RunCli("track " + kExamples + "/scenarios/turn90.yaml --controller " +
                               controller + " --cells 2 --no-plot --trajectory-every 0 " + extra +
                               "--replan-period-ms 200 --out " + Path(controller));
    ASSERT_EQ(r.status, 0) << r.output;
    // Each on its own default reserve: the re-planner keeps back less of the turning authority
    // (it re-plans for the cell as estimated).
    const std::string reserve = controller == "tracking" ? "turn reserve 0.25, turn-rate reserve 0,"
                                                         : "turn reserve 0.1, turn-rate reserve 0,";
    EXPECT_NE(r.output.find("plan to track (" + reserve), std::string::npos) << r.output;
    const auto summary = nlohmann::json::parse(Read(Path(controller) + "/summary.json"));
    EXPECT_EQ(summary["controller"], controller);
    // The tracked plan keeps a reserve, so it is longer than the nominal one.
    EXPECT_GT(summary["tracked_plan_duration_s"].get<double>(),
              summary["nominal_duration_s"].get<double>());
    EXPECT_EQ(summary["clipped_ticks"], 0);
    if (controller == "tracking") {
      // No background work: nothing counted, nothing timed.
      EXPECT_TRUE(summary["controller_counts"].is_null());
      EXPECT_TRUE(summary["background_solve_ms"].is_null());
    } else {
      // The re-planner's requests, each installed, failed, refused, or pending at a cell's end,
      // and every solve timed.
      const auto& n = summary["controller_counts"];
      const long requested = n["requested"].get<long>();
      const long settled = n["installed"].get<long>() + n["failed"].get<long>() +
                           n["stale"].get<long>() + n["worse"].get<long>();
      EXPECT_GT(requested, 0);
      EXPECT_LE(settled, requested);
      EXPECT_LE(requested, settled + 2);  // 2 cells
      const auto& solves = summary["background_solve_ms"];
      EXPECT_GE(solves["count"].get<long>(), settled);
      EXPECT_LE(solves["count"].get<long>(), requested);
      EXPECT_GT(solves["p50"].get<double>(), 0.0);
      EXPECT_LE(solves["p50"].get<double>(), solves["p99"].get<double>());
      EXPECT_NE(r.output.find("background solves: "), std::string::npos) << r.output;
      // The same cells with the warm start let pass the disc by: fewer re-plans start cold.
      const CliResult loose =
          RunCli("track " + kExamples + "/scenarios/turn90.yaml --controller " + controller +
                 " --cells 2 --no-plot --trajectory-every 0 " + extra +
                 "--replan-period-ms 200 --warm-start-capture-um 1000 " + "--out " + Path("loose"));
      ASSERT_EQ(loose.status, 0) << loose.output;
      const auto other = nlohmann::json::parse(Read(Path("loose") + "/summary.json"));
      EXPECT_LT(other["controller_counts"]["cold_started"].get<long>(),
                n["cold_started"].get<long>());
    }
  }
}

// The loop closes: simulate cells (track --track-files), calibrate on their tracks, and the
// fitted cell is a cell: block a scenario takes.
TEST_F(CliTrack, TrackFilesCalibrateIntoACellBlock) {
  ASSERT_EQ(RunCli("track " + kExamples + "/scenarios/turn90.yaml --controller point --cells 2 " +
                   "--sway none --mismatch-fraction 0 --no-plot --trajectory-every 2 " +
                   "--track-files --out " + Path("sim"))
                .status,
            0);
  ASSERT_TRUE(fs::exists(Path("sim") + "/track_000001.csv"));
  const CliResult r = RunCli("calibrate " + Path("sim") + "/track_000000.csv " + Path("sim") +
                             "/track_000001.csv --fit f0n_N_per_m,delta --out " + Path("cal"));
  ASSERT_EQ(r.status, 0) << r.output;
  for (const char* f : {"cell.yaml", "summary.json", "fit.png"})
    EXPECT_TRUE(fs::exists(Path("cal") + "/" + f)) << f;
  const auto summary = nlohmann::json::parse(Read(Path("cal") + "/summary.json"));
  for (const char* key : {"parameters", "correlation", "rms_residual_um", "evaluations",
                          "algorithm", "status", "warnings"})
    EXPECT_TRUE(summary.contains(key)) << key;
  // Noise-free tracks of the nominal cell: Table 1's values come back (to the model's own
  // error, the overdamped fit against the full model's tracks).
  EXPECT_NEAR(summary["parameters"]["f0n_N_per_m"]["value"].get<double>(), 4.71e-6,
              0.005 * 4.71e-6);
  EXPECT_NEAR(summary["parameters"]["delta"]["value"].get<double>(), 7.5, 0.005 * 7.5);
  // The cell block goes into a scenario as it is.
  std::ofstream scenario(Path("fitted.yaml"));
  scenario << "start: {x_um: 0, y_um: 0, heading_deg: 0}\nwaypoints: [{x_um: 500, y_um: 0}]\n"
           << Read(Path("cal") + "/cell.yaml");
  scenario.close();
  const CliResult plan = RunCli("plan " + Path("fitted.yaml") + " --out " + Path("plan"));
  EXPECT_EQ(plan.status, 0) << plan.output;
  // Too few evaluations: not converged, exit 1, outputs still written.
  const CliResult short_run =
      RunCli("calibrate " + Path("sim") + "/track_000000.csv --max-evaluations 2 --no-plot --out " +
             Path("short"));
  EXPECT_EQ(short_run.status, 1) << short_run.output;
}

class CliBadCalibrate : public CliTrack,
                        public ::testing::WithParamInterface<std::pair<std::string, std::string>> {
};

TEST_P(CliBadCalibrate, ExitsTwoNamingTheFileAndLineAndWritesNothing) {
  const std::string file = Path("bad.csv");
  std::ofstream(file) << GetParam().first;
  const CliResult r = RunCli("calibrate " + file + " --out " + Path("out"));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find(file + GetParam().second), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(Path("out") + "/summary.json"));
}

INSTANTIATE_TEST_SUITE_P(
    Tracks, CliBadCalibrate,
    ::testing::Values(
        std::make_pair(std::string("t_s,X_um,Y_um,phi_deg,Ex_V_per_cm,Ey_V_per_cm\n0,0,0,0,1,0\n"),
                       std::string(": a track needs at least two rows")),
        std::make_pair(std::string("t_s,X_um,Y_um,Ex_V_per_cm,Ey_V_per_cm\n0,0,0,1,0\n"
                                   "0.2,1,0,1,0\n0.1,2,0,1,0\n"),
                       std::string(":4: t_s must increase")),
        std::make_pair(std::string("t_s,X_um,Y_um,Ex_V_per_cm,Ey_V_per_cm\n0,0,0,1,0\n"
                                   "0.1,NaN,0,1,0\n"),
                       std::string(":3: column X_um")),
        std::make_pair(std::string("t_s,X_um,Y_um,phi_deg\n0,0,0,0\n0.1,1,0,0\n"),
                       std::string(":1: expected the header"))));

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
    ::testing::Values(
        BadTrack{"UnknownController", "--controller pid", "--controller must be"},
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
        BadTrack{"BadReserve", "--controller tracking --reserve-turn 2",
                 "--reserve-*: tracking reserve: turn_reserve"},
        BadTrack{"NaNReserveTurn", "--controller tracking --reserve-turn nan",
                 "--reserve-*: tracking reserve: turn_reserve"},
        BadTrack{"NegativeReserveClearance",
                 "--controller receding-horizon --reserve-clearance-um -5",
                 "--reserve-*: tracking reserve: clearance"},
        BadTrack{"BadReserveRate", "--controller receding-horizon --reserve-rate 0.95",
                 "--reserve-*: tracking reserve: rate_reserve"},
        BadTrack{"BadReserveTurnRate", "--controller receding-horizon --reserve-turn-rate 1",
                 "--reserve-*: tracking reserve: turn_rate_reserve"},
        BadTrack{"NaNReserveTurnRate", "--controller tracking --reserve-turn-rate nan",
                 "--reserve-*: tracking reserve: turn_rate_reserve"},
        BadTrack{"NegativeLagSettling", "--controller tracking --lag-settling-ms -1",
                 "--lag-settling-ms must be in [0, 10000]"},
        BadTrack{"NaNLagSettling", "--controller receding-horizon --lag-settling-ms nan",
                 "--lag-settling-ms must be in [0, 10000]"},
        BadTrack{"BadReserveMinField", "--controller tracking --reserve-min-field 1",
                 "--reserve-*: tracking reserve: min_field_fraction"},
        BadTrack{"ZeroReplanPeriod",
                 "--controller receding-horizon "
                 "--replan-period-ms 0",
                 "--replan-period-ms must be in"},
        BadTrack{"NegativeJudgeMargin", "--controller tracking --judge-margin-sigmas -1",
                 "--judge-margin-sigmas must be in"},
        BadTrack{"NegativeFirstCell", "--first-cell -1", "--first-cell must be in"},
        BadTrack{"NegativeWarmStartCapture",
                 "--controller receding-horizon --warm-start-capture-um -1",
                 "--warm-start-capture-um"},
        BadTrack{"NaNWarmStartCapture", "--controller receding-horizon --warm-start-capture-um nan",
                 "--warm-start-capture-um"},
        BadTrack{"NegativeTorqueMargin", "--controller receding-horizon --torque-margin -1",
                 "--torque-margin must be in"},
        BadTrack{"HugeObstacleTorqueMargin",
                 "--controller receding-horizon --obstacle-torque-margin 1e300",
                 "--obstacle-torque-margin must be in"},
        BadTrack{"NaNTorquePrior", "--controller tracking --torque-prior-sigma nan",
                 "--torque-prior-sigma must be in"},
        BadTrack{"MissingSchedule", "--controller open-loop --schedule /nonexistent.csv",
                 "/nonexistent.csv"}),
    [](const ::testing::TestParamInfo<BadTrack>& p) { return std::string(p.param.name); });

}  // namespace
