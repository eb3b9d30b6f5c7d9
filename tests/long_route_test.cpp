// Long routes: a start state that carries the field (the join keeps the rate), receding-window
// planning, the whole-route size cap, the obstacle index behind windows and verification.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <string>

#include "galvaplan/model/obstacle_index.hpp"
#include "galvaplan/model/random_route.hpp"
#include "galvaplan/model/route_judge.hpp"
#include "galvaplan/model/scenario_reader.hpp"
#include "galvaplan/model/verification.hpp"
#include "galvaplan/planners/pipeline.hpp"

namespace galvaplan::planners {
namespace {

constexpr double kPi = std::numbers::pi;

model::Scenario Example(const std::string& name) {
  return model::ReadScenarioFile(std::string(GALVAPLAN_SOURCE_DIR) + "/examples/scenarios/" + name +
                                 ".yaml");
}

// The random walk of the route benchmark (random_route.hpp's defaults).
model::Scenario RandomWalk(int waypoints, std::uint64_t seed) {
  model::RandomWalkOptions o;
  o.waypoints = waypoints;
  return model::RandomWalkRoute(o, seed);
}

// The largest |ΔE|/Δt between consecutive rows, the start field taken as a row at t = 0.
double PeakRateFrom(const model::FieldVector& start, const model::FieldSchedule& schedule) {
  double peak = 0.0;
  model::FieldVector previous = start;
  double t = 0.0;
  for (const auto& row : schedule.rows()) {
    const double dt = row.time - t;
    const double de = (row.field - previous).norm();
    peak = std::max(peak, dt > 0.0 ? de / dt : (de > 0.0 ? INFINITY : 0.0));
    previous = row.field;
    t = row.time;
  }
  return peak;
}

TEST(StartField, IsReadFromTheScenarioAndValidated) {
  const model::Scenario s = model::ParseScenario(R"(start: {x_um: 0, y_um: 0, heading_deg: 0,
        field_V_per_cm: [3, -4]}
waypoints: [{x_um: 1000, y_um: 0}]
)",
                                                 "s.yaml");
  ASSERT_TRUE(s.start_field.has_value());
  EXPECT_EQ(*s.start_field, model::FieldVector(300, -400));
  for (const char* bad : {"[6, 0]", "[0.1, 0]", "[1, .nan]", "[1]", "five"}) {
    const std::string text = std::string(
                                 "start: {x_um: 0, y_um: 0, heading_deg: 0, "
                                 "field_V_per_cm: ") +
                             bad + "}\nwaypoints: [{x_um: 1000, y_um: 0}]\n";
    try {
      model::ParseScenario(text, "bad.yaml");
      ADD_FAILURE() << bad;
    } catch (const model::ScenarioError& e) {
      EXPECT_NE(std::string(e.what()).find("bad.yaml:1: start.field_V_per_cm"), std::string::npos)
          << e.what();
    }
  }
}

TEST(StartField, VerificationCallsAScheduleThatDoesNotStartWithItAJump) {
  model::Scenario s = Example("straight");
  s.start_field = model::FieldVector(500, 0);
  const model::FieldSchedule along({{0.0, {500, 0}}, {2.0, {500, 0}}});
  EXPECT_TRUE(model::VerifySchedule(s, along).passed);
  const model::FieldSchedule off({{0.0, {450, 0}}, {2.0, {450, 0}}});
  const model::VerificationReport r = model::VerifySchedule(s, off);
  EXPECT_FALSE(r.passed);
  ASSERT_FALSE(r.violations.empty());
  EXPECT_EQ(r.violations[0].kind, model::Violation::Kind::kRate);
  EXPECT_NE(r.violations[0].message.find("from the start field"), std::string::npos);
}

TEST(StartField, APlanThatContinuesAnotherKeepsTheRateAcrossTheJoin) {
  // The zigzag from a field across the start heading, and from one against it: every plan
  // starts at the given field, so the rate holds from the join on, and it verifies.
  for (const model::FieldVector& e :
       {model::FieldVector(0, 500), model::FieldVector(-300, 200), model::FieldVector(50, 0)}) {
    model::Scenario s = Example("zigzag5");
    s.start_field = e;
    const PlanResult r = Plan(s);
    ASSERT_TRUE(r.summary.IsSuccess()) << r.summary.message;
    EXPECT_EQ(r.schedule.rows().front().field, e);
    EXPECT_LE(PeakRateFrom(e, r.schedule), *s.field.max_rate * (1 + 1e-6));
    EXPECT_TRUE(r.verification.passed);
  }
}

TEST(Windows, ALongRoutePlansInWindowsAndVerifiesWhole) {
  // A seeded 24-waypoint walk: planned in the default windows (3 waypoints, 1 kept), one
  // schedule, verified on the full model over the whole route, the rate held at every join.
  const model::Scenario s = RandomWalk(24, 1003);
  const PlanResult r = Plan(s);
  ASSERT_TRUE(r.summary.IsSuccess()) << r.summary.message;
  EXPECT_GE(r.summary.windows, 22);
  EXPECT_TRUE(r.verification.passed);
  EXPECT_EQ(r.verification.waypoints.size(), 24u);
  EXPECT_LE(model::PeakRate(r.schedule).rate, *s.field.max_rate * (1 + 1e-6));
}

TEST(Windows, TheExamplesAreSolvedWholeAsBefore) {
  // Routes of up to five waypoints are one problem whatever the horizon.
  for (const char* name : {"zigzag5", "turn90"}) {
    PlanOptions whole;
    whole.horizon_waypoints = 0;
    const PlanResult a = Plan(Example(name));
    const PlanResult b = Plan(Example(name), whole);
    ASSERT_TRUE(a.summary.IsSuccess());
    EXPECT_EQ(a.summary.windows, 1);
    EXPECT_EQ(a.schedule.rows().size(), b.schedule.rows().size());
    EXPECT_EQ(a.summary.duration, b.summary.duration);
  }
}

TEST(Windows, ATwoHundredWaypointRoutePlansAndVerifies) {
  const model::Scenario s = RandomWalk(200, 4242);
  const PlanResult r = Plan(s);
  ASSERT_TRUE(r.summary.IsSuccess()) << r.summary.message;
  EXPECT_EQ(r.verification.waypoints.size(), 200u);
  EXPECT_TRUE(r.verification.passed);
}

TEST(Windows, ObstaclesFarFromEveryWindowAreLeftOutAndStillVerified) {
  // 100,000 discs, all at least 5 mm from a 12-waypoint route (within ~4 mm of the origin):
  // no window's problem sees one, verification checks the path against all of them.
  model::Scenario s = RandomWalk(12, 99);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  while (s.obstacles.size() < 100000) {
    const Eigen::Vector2d c(0.03 * u(rng), 0.03 * u(rng));
    if (c.norm() > 0.01) s.obstacles.push_back({c, 20e-6});
  }
  const PlanResult r = Plan(s);
  ASSERT_TRUE(r.summary.IsSuccess()) << r.summary.message;
  EXPECT_TRUE(r.verification.passed);
  EXPECT_EQ(r.verification.violations.size(), 0u);
}

TEST(Windows, AWholeRouteBeyondTheCapIsAStatusNotACrash) {
  const model::Scenario s = RandomWalk(10000, 7);
  PlanOptions whole;
  whole.horizon_waypoints = 0;
  const PlanResult r = Plan(s, whole);
  EXPECT_FALSE(r.summary.IsSuccess());
  EXPECT_NE(r.summary.message.find("plan it in windows"), std::string::npos);
  EXPECT_TRUE(r.schedule.empty());
}

TEST(Windows, OptionsAreValidated) {
  PlanOptions o;
  o.horizon_waypoints = 1;
  EXPECT_THROW(o.Validate(), std::invalid_argument);
  o = {};
  o.commit_waypoints = 3;  // not below the horizon of 3
  EXPECT_THROW(o.Validate(), std::invalid_argument);
}

TEST(ObstacleIndex, FindsWhatAScanFindsAndPathConstraintsAgree) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-2e-3, 2e-3), r(5e-6, 60e-6);
  std::vector<model::Obstacle> obstacles;
  for (int i = 0; i < 2000; ++i)
    obstacles.push_back({Eigen::Vector2d(u(rng), u(rng)), r(rng)});
  const model::ObstacleIndex index(obstacles);
  for (int q = 0; q < 50; ++q) {
    const Eigen::Vector2d a(u(rng), u(rng)), b = a + Eigen::Vector2d(3e-4, -2e-4);
    const Eigen::Vector2d lo = a.cwiseMin(b), hi = a.cwiseMax(b);
    std::vector<std::size_t> scan;
    for (std::size_t i = 0; i < obstacles.size(); ++i) {
      const Eigen::Vector2d c = obstacles[i].centre.cwiseMax(lo).cwiseMin(hi);
      if ((c - obstacles[i].centre).norm() <= obstacles[i].radius + 1e-5) scan.push_back(i);
    }
    EXPECT_EQ(index.InBox(lo, hi, 1e-5), scan);
  }
  // A path through the field of discs: the indexed checks and a check of every disc against
  // every chord find the same contacts.
  const std::optional<model::Chamber> none;
  model::PathConstraints indexed(none, obstacles);
  int touched = 0;
  std::vector<model::Pose> path;
  for (int k = 0; k <= 4000; ++k) {
    const double t = 1e-3 * k;
    path.push_back({-2e-3 + 1e-3 * t, 1.5e-3 * std::sin(2 * t), 0.0});
  }
  for (std::size_t k = 0; k < path.size(); ++k)
    indexed.Add(1e-3 * static_cast<double>(k), path[k]);
  for (std::size_t i = 0; i < obstacles.size(); ++i) {
    std::vector<model::Obstacle> one{obstacles[i]};
    model::PathConstraints alone(none, one);
    for (std::size_t k = 0; k < path.size(); ++k)
      alone.Add(1e-3 * static_cast<double>(k), path[k]);
    EXPECT_EQ(indexed.contacts()[i].touched, alone.contacts()[0].touched) << i;
    if (alone.contacts()[0].touched) {
      ++touched;
      EXPECT_EQ(indexed.contacts()[i].first_time, alone.contacts()[0].first_time);
      EXPECT_EQ(indexed.contacts()[i].deepest, alone.contacts()[0].deepest);
    }
  }
  EXPECT_GT(touched, 5);  // the test path does meet discs
}

}  // namespace
}  // namespace galvaplan::planners
