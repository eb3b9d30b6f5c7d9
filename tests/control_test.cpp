// The controller interface, the two baselines and the closed-loop Monte Carlo.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "allocation_counter.hpp"
#include "galvaplan/control/baselines.hpp"
#include "galvaplan/control/closed_loop.hpp"
#include "galvaplan/model/scenario_reader.hpp"

namespace galvaplan::control {
namespace {

using model::FieldSchedule;
using model::Scenario;

constexpr double kPi = std::numbers::pi;

Scenario Straight(const std::string& plant) {
  return model::ParseScenario(R"(start: {x_um: 0, y_um: 0, heading_deg: 0}
chamber: {x_min_um: -3000, x_max_um: 3000, y_min_um: -3000, y_max_um: 3000}
waypoints: [{x_um: 1000, y_um: 0, radius_um: 25}]
max_duration_s: 10
)" + plant,
                              "straight");
}

const char* kQuiet =
    "plant: {sway: none, noise_magnitude: 0, mismatch_fraction: 0, start_error_um: 0, "
    "start_error_deg: 0, position_noise_um: 0, angle_noise_deg: 0}\n";

// 5 V/cm along +X for 1.3 s: reaches the straight waypoint at 1.22 s on the nominal cell.
FieldSchedule Along(double duration) {
  return FieldSchedule({{0.0, model::FieldVector(500, 0)}, {duration, model::FieldVector(500, 0)}});
}

ControllerFactory OpenLoop(const FieldSchedule& schedule) {
  return [schedule] { return std::make_unique<OpenLoopController>(schedule); };
}
ControllerFactory Point() {
  return [] { return std::make_unique<PointAtWaypointController>(); };
}

TEST(WilsonInterval, MatchesClosedFormsAndTables) {
  // No success: the upper end is z² / (n + z²).
  const auto none = WilsonInterval(0, 200);
  EXPECT_EQ(none[0], 0.0);
  EXPECT_NEAR(none[1], 3.8416 / 203.8416, 1e-12);
  // Symmetric in successes and failures.
  const auto all = WilsonInterval(200, 200);
  EXPECT_NEAR(all[0], 1.0 - none[1], 1e-12);
  EXPECT_EQ(all[1], 1.0);
  // 5 of 10 at 95 %: [0.2366, 0.7634] (Newcombe 1998, Table I).
  const auto half = WilsonInterval(5, 10);
  EXPECT_NEAR(half[0], 0.2366, 1e-4);
  EXPECT_NEAR(half[1], 0.7634, 1e-4);
}

TEST(DefaultTimeout, IsTenSecondsPlusFourTimesTheRouteAtTheRegularSpeed) {
  Scenario s = Straight("");
  s.max_duration.reset();
  // v0 = 2 f0n l / (6 π μ R) (Eq. 11): 2 · 4.71e-6 · 10e-6 / (6π · 1e-3 · 12.5e-6) = 399.8 µm/s.
  const double v0 = 2 * 4.71e-6 * 10e-6 / (6 * kPi * 1e-3 * 12.5e-6);
  EXPECT_NEAR(DefaultTimeout(s), 10.0 + 4.0 * 1e-3 / v0, 1e-9);
}

TEST(OpenLoop, APlanThatVerifiesSucceedsOnTheQuietPlantAndFailsInTheReferenceWorld) {
  ClosedLoopOptions o;
  o.cells = 20;
  o.seed = 4;
  const ClosedLoopSummary quiet = RunClosedLoop(Straight(kQuiet), OpenLoop(Along(1.3)), o);
  EXPECT_EQ(quiet.succeeded, 20);
  EXPECT_EQ(quiet.clipped_ticks, 0);
  // Reached at 975 µm / 800 µm/s + M/D = 1.2189 s; the median is a histogram bin's midpoint.
  EXPECT_NEAR(quiet.completion_median, 1.2189, 1e-3);
  // The reference condition (sway, mismatch, start error): most cells miss (measured on the
  // straight example's optimal plan: 2 of 200). 40 cells, seeded; at most a quarter succeed.
  o.cells = 40;
  const ClosedLoopSummary reference = RunClosedLoop(Straight(""), OpenLoop(Along(1.3)), o);
  EXPECT_LT(reference.succeeded, 10);
  EXPECT_EQ(reference.missed_waypoint + reference.chamber + reference.collision +
                reference.timeout + reference.succeeded,
            40);
}

TEST(OpenLoop, AScheduleThatEndsShortIsAMissAndAShortDeadlineATimeout) {
  ClosedLoopOptions o;
  o.cells = 4;
  // 0.3 s of field, then 0.5 s of grace: the cell gets to ~640 µm, short of the disc at 975 µm.
  const ClosedLoopSummary short_schedule = RunClosedLoop(Straight(kQuiet), OpenLoop(Along(0.3)), o);
  EXPECT_EQ(short_schedule.missed_waypoint, 4);
  // A controller still at work when the deadline passes: a timeout.
  o.timeout = 0.5;
  const ClosedLoopSummary late = RunClosedLoop(Straight(kQuiet), Point(), o);
  EXPECT_EQ(late.timeout, 4);
}

TEST(PointAtWaypoint, ReachesAWaypointAheadOnTheQuietPlant) {
  ClosedLoopOptions o;
  o.cells = 4;
  const ClosedLoopSummary summary = RunClosedLoop(Straight(kQuiet), Point(), o);
  EXPECT_EQ(summary.succeeded, 4);
  // Aimed at the waypoint from the start, the cell swims straight to it, 10 ms of camera latency
  // later than the open-loop 1.2189 s at most.
  EXPECT_NEAR(summary.completion_median, 1.2189, 0.011);
}

TEST(PointAtWaypoint, KeepsTheBoundsOnEveryTickAndOrbitsAWaypointOffItsBow) {
  // A waypoint 63° off the start heading: the cell turns toward the field but swims fastest
  // across it (F at 90° is twice F at 0°), and settles on an orbit about the waypoint where the
  // field points at the centre: radius v(90°)/ω(90°) ≈ 1600 µm/s / 5.2 rad/s ≈ 300 µm. The
  // baseline never gets there on the quiet plant; perturbations knock it off the orbit.
  const Scenario s = model::ParseScenario(R"(start: {x_um: 0, y_um: 0, heading_deg: 0}
waypoints:
  - {x_um: 300, y_um: 600, radius_um: 30}
  - {x_um: -400, y_um: 200, radius_um: 30}
max_duration_s: 20
)" + std::string(kQuiet),
                                          "two");
  ClosedLoopOptions o;
  o.cells = 6;
  o.trajectory_stride = 1;
  const double max_step = *s.field.max_rate * 1e-3;
  int rows = 0;
  double closest = 1.0;
  o.on_cell = [&](const CellRecord& r) {
    EXPECT_EQ(r.outcome, Outcome::kTimeout) << r.index;
    for (std::size_t k = 0; k < r.trajectory.size(); ++k) {
      if (r.trajectory[k].time > 5.0) {
        closest =
            std::min(closest, std::hypot(r.trajectory[k].x - 300e-6, r.trajectory[k].y - 600e-6));
      }
      const Eigen::Vector2d e(r.trajectory[k].ex, r.trajectory[k].ey);
      EXPECT_LE(e.norm(), s.field.max_magnitude * (1 + 1e-12));
      if (k > 0) {
        const Eigen::Vector2d d(r.trajectory[k - 1].ex, r.trajectory[k - 1].ey);
        EXPECT_LE((e - d).norm(), max_step * (1 + 1e-9)) << r.index << " tick " << k;
      }
      ++rows;
    }
  };
  const ClosedLoopSummary summary = RunClosedLoop(s, Point(), o);
  EXPECT_EQ(summary.succeeded, 0);
  EXPECT_EQ(summary.clipped_ticks, 0);  // the controller kept the limits itself
  EXPECT_GT(rows, 100000);
  EXPECT_GT(closest, 200e-6);  // on the orbit
  EXPECT_LT(closest, 400e-6);
}

TEST(Controllers, UpdateNeitherAllocatesNorThrows) {
  const Scenario s = Straight("");
  ControlContext context;
  context.scenario = &s;
  OpenLoopController open(Along(1.3));
  PointAtWaypointController point;
  const Measurement probe;
  static_assert(noexcept(open.Update(probe)));
  static_assert(noexcept(point.Update(probe)));
  for (Controller* c : std::initializer_list<Controller*>{&open, &point}) {
    c->Reset(context);
    Measurement m;
    const long before = galvaplan::testing::AllocationCount();
    for (int k = 0; k < 5000; ++k) {
      m.time = 1e-3 * k;
      m.valid = k > 10;
      m.frame_time = m.time - 0.01;
      m.position = Eigen::Vector2d(0.2e-6 * k, 1e-6 * std::sin(0.01 * k));
      m.body_angle = 0.3 * std::sin(0.002 * k);
      const model::FieldVector e = c->Update(m);
      EXPECT_TRUE(e.allFinite());
    }
    EXPECT_EQ(galvaplan::testing::AllocationCount(), before) << c->name();
  }
}

TEST(ClosedLoop, TheSameSeedGivesTheSameRunOnAnyNumberOfThreads) {
  const Scenario s = model::ParseScenario(R"(start: {x_um: 0, y_um: 0, heading_deg: 0}
waypoints: [{x_um: 300, y_um: 600, radius_um: 30}]
max_duration_s: 6
)",
                                          "turn");  // the reference condition
  std::vector<std::vector<TrajectoryRow>> runs[3];
  std::vector<int> outcomes[3];
  ClosedLoopSummary summaries[3];
  for (int threads = 1; threads <= 3; ++threads) {
    ClosedLoopOptions o;
    o.cells = 9;
    o.seed = 21;
    o.threads = threads;
    o.trajectory_stride = 1;
    o.on_cell = [&, threads](const CellRecord& r) {
      EXPECT_EQ(r.index, static_cast<int>(runs[threads - 1].size()));  // in cell order
      runs[threads - 1].push_back(r.trajectory);
      outcomes[threads - 1].push_back(static_cast<int>(r.outcome) * 1000000 +
                                      static_cast<int>(r.ticks));
    };
    summaries[threads - 1] = RunClosedLoop(s, Point(), o);
  }
  for (int k = 1; k < 3; ++k) {
    ASSERT_EQ(runs[k].size(), runs[0].size());
    EXPECT_EQ(outcomes[k], outcomes[0]);
    for (std::size_t c = 0; c < runs[0].size(); ++c) {
      ASSERT_EQ(runs[k][c].size(), runs[0][c].size()) << c;
      for (std::size_t i = 0; i < runs[0][c].size(); ++i) {
        const TrajectoryRow &a = runs[0][c][i], &b = runs[k][c][i];
        ASSERT_TRUE(a.time == b.time && a.x == b.x && a.y == b.y && a.body_angle == b.body_angle &&
                    a.ex == b.ex && a.ey == b.ey)
            << "cell " << c << " row " << i;
      }
    }
    EXPECT_EQ(summaries[k].succeeded, summaries[0].succeeded);
    EXPECT_EQ(summaries[k].completion_median, summaries[0].completion_median);
    EXPECT_EQ(summaries[k].completion_max, summaries[0].completion_max);
    EXPECT_EQ(summaries[k].ticks, summaries[0].ticks);
  }
  // The cells differ from one another.
  EXPECT_NE(runs[0][0].back().x, runs[0][1].back().x);
}

class ThrowingController final : public Controller {
 public:
  const char* name() const noexcept override { return "throwing"; }
  void Reset(const ControlContext&) override { throw std::invalid_argument("no route"); }
  model::FieldVector Update(const Measurement&) noexcept override { return {0, 0}; }
};

TEST(ClosedLoop, AControllersResetErrorReachesTheCaller) {
  ClosedLoopOptions o;
  o.cells = 50;
  o.threads = 2;
  EXPECT_THROW(RunClosedLoop(
                   Straight(""), [] { return std::make_unique<ThrowingController>(); }, o),
               std::invalid_argument);
  o.cells = 0;
  EXPECT_THROW(RunClosedLoop(Straight(""), Point(), o), std::invalid_argument);
  o.cells = 1;
  o.first_cell = -1;
  EXPECT_THROW(RunClosedLoop(Straight(""), Point(), o), std::invalid_argument);
}

// first_cell: a run of one cell from the seed's cell 3 is that cell of a run of five, tick for
// tick (its draws and its trajectory), and is numbered 3.
TEST(ClosedLoop, RunsOneCellOfALargerRunAgainAlone) {
  std::vector<CellRecord> five, one;
  ClosedLoopOptions o;
  o.cells = 5;
  o.seed = 7;
  o.trajectory_stride = 10;
  o.on_cell = [&](const CellRecord& r) { five.push_back(r); };
  RunClosedLoop(Straight(""), Point(), o);
  o.cells = 1;
  o.first_cell = 3;
  o.on_cell = [&](const CellRecord& r) { one.push_back(r); };
  RunClosedLoop(Straight(""), Point(), o);
  ASSERT_EQ(five.size(), 5u);
  ASSERT_EQ(one.size(), 1u);
  EXPECT_EQ(one[0].index, 3);
  EXPECT_EQ(one[0].outcome, five[3].outcome);
  EXPECT_EQ(one[0].time, five[3].time);
  EXPECT_EQ(one[0].cell.start.heading, five[3].cell.start.heading);
  EXPECT_EQ(one[0].cell.sway_parameters.phase, five[3].cell.sway_parameters.phase);
  ASSERT_EQ(one[0].trajectory.size(), five[3].trajectory.size());
  for (std::size_t k = 0; k < one[0].trajectory.size(); ++k) {
    EXPECT_EQ(one[0].trajectory[k].x, five[3].trajectory[k].x);
    EXPECT_EQ(one[0].trajectory[k].ex, five[3].trajectory[k].ex);
  }
  // And not cell 0's.
  EXPECT_NE(one[0].cell.start.heading, five[0].cell.start.heading);
}

// Counts add up by name, in the order first added; histograms of one bin width merge bin by
// bin, and their quantiles are bin midpoints.
TEST(ControllerTally, AddsCountsByNameAndSolveTimesByBin) {
  constexpr double kBin = 1e-3;
  constexpr double kExact = 1e-15;  // midpoints: products of small integers and kBin
  ControllerTally a;
  EXPECT_TRUE(a.empty());
  EXPECT_EQ(a.SolveTimeQuantile(0.5), 0.0);
  a.Add("requested", 2);
  a.Add("failed", 1);
  a.Add("requested", 3);
  ASSERT_EQ(a.counts.size(), 2u);
  EXPECT_EQ(a.counts[0].first, "requested");
  EXPECT_EQ(a.Count("requested"), 5);
  EXPECT_EQ(a.Count("failed"), 1);
  EXPECT_EQ(a.Count("never"), 0);
  a.AddSolveTimes({0, 2, 0, 1}, kBin);  // two solves in [1, 2) ms, one in [3, 4) ms
  EXPECT_EQ(a.Solves(), 3);
  EXPECT_NEAR(a.SolveTimeQuantile(0.5), 1.5 * kBin, kExact);
  EXPECT_NEAR(a.SolveTimeQuantile(1.0), 3.5 * kBin, kExact);

  ControllerTally b;
  b.Add("stale", 4);
  b.Add("requested", 1);
  b.AddSolveTimes({0, 0, 0, 0, 0, 6}, kBin);  // a longer histogram: six in [5, 6) ms
  a.Merge(b);
  ASSERT_EQ(a.counts.size(), 3u);
  EXPECT_EQ(a.counts[2].first, "stale");
  EXPECT_EQ(a.Count("requested"), 6);
  EXPECT_EQ(a.Solves(), 9);
  EXPECT_NEAR(a.SolveTimeQuantile(0.5), 5.5 * kBin, kExact);  // the 5th of 9

  EXPECT_THROW(a.AddSolveTimes({1}, 2 * kBin), std::invalid_argument);  // another width
  EXPECT_THROW(ControllerTally().AddSolveTimes({1}, 0.0), std::invalid_argument);
}

// A controller that counts its Update calls, and times one "solve" per cell.
class CountingController final : public Controller {
 public:
  [[nodiscard]] const char* name() const noexcept override { return "counting"; }
  void Reset(const ControlContext&) override { updates_ = 0; }
  FieldVector Update(const Measurement&) noexcept override {
    ++updates_;
    return FieldVector(500, 0);
  }
  void Tally(ControllerTally& tally) const override {
    tally.Add("updates", updates_);
    tally.Add("cells", 1);
    tally.AddSolveTimes({0, 0, 1}, 1e-3);
  }

 private:
  long updates_ = 0;
};

// The closed loop adds each cell's tally to the run's: one Update per tick of every cell, one
// entry per cell — the same on any number of threads. A controller that counts nothing leaves
// the tally empty.
TEST(ClosedLoop, AddsUpWhatTheControllersCount) {
  const ControllerFactory counting = [] { return std::make_unique<CountingController>(); };
  for (int threads : {1, 3}) {
    ClosedLoopOptions o;
    o.cells = 5;
    o.threads = threads;
    const ClosedLoopSummary r = RunClosedLoop(Straight(kQuiet), counting, o);
    EXPECT_EQ(r.tally.Count("updates"), r.ticks) << threads;
    EXPECT_EQ(r.tally.Count("cells"), 5) << threads;
    EXPECT_EQ(r.tally.Solves(), 5) << threads;
    EXPECT_NE(r.FullReport().find("counting: updates " + std::to_string(r.ticks) + ", cells 5"),
              std::string::npos)
        << r.FullReport();
  }
  ClosedLoopOptions o;
  o.cells = 2;
  EXPECT_TRUE(RunClosedLoop(Straight(kQuiet), Point(), o).tally.empty());
}

}  // namespace
}  // namespace galvaplan::control
