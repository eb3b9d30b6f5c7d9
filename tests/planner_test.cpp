// The kinodynamic planner (OMPL) and the plan() pipeline: the field ramp and its schedule rows,
// statistical success over seeds on every example scenario (in the manner of OMPL's own planner
// tests), obstacles never entered along the verified path, the rate limit held, reproducibility
// by seed, and the statuses of impossible problems.
#include "galvaplan/planners/kinodynamic_planner.hpp"

#include <gtest/gtest.h>

#include <ompl/util/Console.h>

#include <cmath>
#include <string>
#include <thread>

#include "field_ramp.hpp"
#include "galvaplan/model/scenario_reader.hpp"
#include "galvaplan/model/verification.hpp"
#include "galvaplan/planners/pipeline.hpp"
#include "ompl_messages.hpp"
#include "planning_space.hpp"

namespace galvaplan::planners {
namespace {

using Algorithm = KinodynamicPlanner::Options::Algorithm;
using Termination = KinodynamicPlanner::Summary::Termination;
using detail::FieldRamp;
using detail::ScheduleBuilder;

// Rounding in t·ρ and in sums of row times: far below the resolution of any bound.
constexpr double kRowTolerance = 1e-9;

// Planning budgets are wall time; under AddressSanitizer (make sanitize) everything runs 3–5×
// slower, so the budgets of the statistical tests grow by this factor there.
#if defined(__SANITIZE_ADDRESS__)
constexpr double kSlowdown = 5.0;
#else
constexpr double kSlowdown = 1.0;
#endif

model::Scenario Example(const std::string& name) {
  return model::ReadScenarioFile(std::string(GALVAPLAN_SOURCE_DIR) + "/examples/scenarios/" + name +
                                 ".yaml");
}

// Smallest distance from `c` to the segment [a, b] (an independent check of the path's chords).
double SegmentDistance(const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                       const Eigen::Vector2d& c) {
  const Eigen::Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double s = len2 > 0.0 ? std::clamp((c - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (a + s * ab - c).norm();
}

TEST(FieldRamp, ReachesTheTargetAtTheRateLimitThenHolds) {
  const FieldRamp ramp{{500, 0}, {0, 500}, 2500.0};  // |ΔE| = 500√2 V/m at 25 V/cm/s
  EXPECT_NEAR(ramp.Duration(), 500.0 * std::sqrt(2.0) / 2500.0, 1e-15);
  const model::FieldVector mid = ramp.At(0.5 * ramp.Duration());
  EXPECT_NEAR(mid.x(), 250.0, 1e-12);
  EXPECT_NEAR(mid.y(), 250.0, 1e-12);
  EXPECT_EQ(ramp.At(ramp.Duration()), ramp.target);
  EXPECT_EQ(ramp.At(10.0), ramp.target);
  const FieldRamp jump{{500, 0}, {0, 500}, std::numeric_limits<double>::infinity()};
  EXPECT_EQ(jump.Duration(), 0.0);
  EXPECT_EQ(jump.At(1e-9), jump.target);
}

TEST(ScheduleBuilder, WritesTheRampedFieldAsLinearRows) {
  const double rate = 2500.0;
  ScheduleBuilder b({500, 0});
  b.Apply({0, 500}, 0.5, rate);   // ramp of 0.2828 s, then held to 0.5 s
  b.Apply({0, 500}, 0.3, rate);   // the same target: the hold continues (row merged away)
  b.Apply({-500, 0}, 0.1, rate);  // ramp cut short after 0.1 s: 250 V/m along the chord
  const model::FieldSchedule s = b.Build();
  const auto& rows = s.rows();
  ASSERT_EQ(rows.size(), 4u);
  EXPECT_NEAR(rows[1].time, 500.0 * std::sqrt(2.0) / rate, kRowTolerance);
  EXPECT_EQ(rows[1].field, model::FieldVector(0, 500));
  EXPECT_NEAR(rows[2].time, 0.8, kRowTolerance);
  EXPECT_NEAR(rows[3].time, 0.9, kRowTolerance);
  const model::FieldVector end =
      model::FieldVector(0, 500) + 250.0 * model::FieldVector(-1, -1).normalized();
  EXPECT_NEAR((rows[3].field - end).norm(), 0.0, kRowTolerance);
  EXPECT_LE(model::PeakRate(s).rate, rate * (1.0 + kRowTolerance));
  EXPECT_FALSE(s.HasJumps());

  ScheduleBuilder jumps({500, 0});
  jumps.Apply({0, 500}, 0.5, std::numeric_limits<double>::infinity());
  EXPECT_TRUE(jumps.Build().HasJumps());
}

// The validity margins of the header, against independent numbers: the off-axis propulsion
// maximum of Eq. 6 at 5 V/cm, 1651.6 µm/s at 75.0° (docs/model.md, from the geometric
// construction), and the chord of a ramp step.
TEST(PlanningContext, MarginsCoverTheMotionAndTheFieldBetweenChecks) {
  const model::Scenario scenario = Example("obstacle");
  KinodynamicPlanner::Options o;
  const detail::PlanningContext c(scenario, o);
  constexpr double kOffAxisMaximum = 1651.6e-6;  // m/s, to 0.1 µm/s
  EXPECT_GE(c.max_speed, kOffAxisMaximum);
  EXPECT_LE(c.max_speed, 1.05 * kOffAxisMaximum);  // not wastefully large
  EXPECT_NEAR(c.margin, o.clearance + 0.5 * c.max_speed * o.propagation_step, 1e-15);
  EXPECT_NEAR(c.obstacles[0].radius, scenario.obstacles[0].radius + c.margin, 1e-15);
  // Two states at |E| = E_min' a ramp step ρh apart: the chord between them clears E_min.
  // (The ramp runs at c.rate, a hair below the limit.)
  EXPECT_LE(c.rate, *scenario.field.max_rate);
  EXPECT_GE(c.rate, *scenario.field.max_rate * (1.0 - 1e-5));
  const double half_chord = 0.5 * c.rate * o.propagation_step;
  EXPECT_GE(std::sqrt(c.min_field * c.min_field - half_chord * half_chord),
            scenario.field.min_magnitude);
  EXPECT_LE(c.min_field, 1.05 * scenario.field.min_magnitude);
}

TEST(KinodynamicPlannerOptions, ValidationNamesTheOption) {
  KinodynamicPlanner::Options o;
  EXPECT_EQ(o.ValidationError(), "");
  o.time_limit = std::nan("");
  EXPECT_NE(o.ValidationError().find("time_limit"), std::string::npos);
  o = {};
  o.max_control_steps = 0;
  EXPECT_NE(o.ValidationError().find("max_control_steps"), std::string::npos);
  o = {};
  o.goal_bias = 1.5;
  EXPECT_THROW(KinodynamicPlanner{o}, std::invalid_argument);
  Algorithm a = Algorithm::kRRT;
  EXPECT_TRUE(ParseAlgorithm("KPIECE1", &a));
  EXPECT_EQ(a, Algorithm::kKPIECE1);
  EXPECT_FALSE(ParseAlgorithm("prm", &a));
}

// Every example, 20 seeds, the default planner: at least 19 solved (95 %) within 5 s each,
// every schedule verified on the full model, its rate within the limit, and the verified path
// (1 ms chords) clear of every obstacle by an independent segment–disc check.
class PlannerOnExample : public ::testing::TestWithParam<const char*> {};

TEST_P(PlannerOnExample, SolvesAtLeast95PercentOfSeeds) {
  constexpr int kSeeds = 20;
  constexpr int kRequired = 19;
  const model::Scenario scenario = Example(GetParam());
  int solved = 0;
  for (int seed = 1; seed <= kSeeds; ++seed) {
    KinodynamicPlanner::Options o;
    o.seed = seed;
    o.time_limit = 5.0 * kSlowdown;
    const auto r = KinodynamicPlanner(o).Plan(scenario);
    if (!r.summary.IsSuccess()) continue;
    ++solved;
    EXPECT_TRUE(r.verification.passed) << seed;
    if (scenario.field.max_rate) {
      EXPECT_LE(model::PeakRate(r.schedule).rate, *scenario.field.max_rate) << seed;
      EXPECT_FALSE(r.schedule.HasJumps()) << seed;
    }
    const auto& states = r.verification.trajectory.states;
    for (const auto& obstacle : scenario.obstacles) {
      for (std::size_t i = 0; i + 1 < states.size(); ++i) {
        const Eigen::Vector2d a(states[i][0], states[i][1]), b(states[i + 1][0], states[i + 1][1]);
        ASSERT_GE(SegmentDistance(a, b, obstacle.centre), obstacle.radius)
            << "seed " << seed << " sample " << i;
      }
    }
  }
  EXPECT_GE(solved, kRequired) << GetParam();
}

INSTANTIATE_TEST_SUITE_P(Examples, PlannerOnExample,
                         ::testing::Values("straight", "turn90", "uturn", "zigzag5", "obstacle",
                                           "narrow_chamber", "wall"));

// The other planners, on the obstacle example: at least 8 of 10 seeds (measured: 10/10 each).
class OtherPlanner : public ::testing::TestWithParam<Algorithm> {};

TEST_P(OtherPlanner, SolvesTheObstacleExample) {
  const model::Scenario scenario = Example("obstacle");
  int solved = 0;
  for (int seed = 1; seed <= 10; ++seed) {
    KinodynamicPlanner::Options o;
    o.algorithm = GetParam();
    o.seed = seed;
    o.time_limit = 5.0 * kSlowdown;
    const auto r = KinodynamicPlanner(o).Plan(scenario);
    solved += r.summary.IsSuccess() ? 1 : 0;
    if (r.summary.IsSuccess()) {
      EXPECT_TRUE(r.verification.passed);
    }
  }
  EXPECT_GE(solved, 8) << AlgorithmName(GetParam());
}

INSTANTIATE_TEST_SUITE_P(Algorithms, OtherPlanner,
                         ::testing::Values(Algorithm::kKPIECE1, Algorithm::kSST, Algorithm::kEST,
                                           Algorithm::kPDST));

TEST(KinodynamicPlanner, TheSameSeedGivesTheSameSchedule) {
  const model::Scenario scenario = Example("zigzag5");
  KinodynamicPlanner::Options o;
  o.seed = 7;
  const auto a = KinodynamicPlanner(o).Plan(scenario);
  const auto b = KinodynamicPlanner(o).Plan(scenario);
  ASSERT_TRUE(a.summary.IsSuccess());
  ASSERT_EQ(a.schedule.rows().size(), b.schedule.rows().size());
  for (std::size_t i = 0; i < a.schedule.rows().size(); ++i) {
    EXPECT_EQ(a.schedule.rows()[i].time, b.schedule.rows()[i].time) << i;
    EXPECT_EQ(a.schedule.rows()[i].field, b.schedule.rows()[i].field) << i;
  }
  o.seed = 8;
  const auto c = KinodynamicPlanner(o).Plan(scenario);
  ASSERT_TRUE(c.summary.IsSuccess());
  EXPECT_NE(a.schedule.Duration(), c.schedule.Duration());
}

TEST(KinodynamicPlanner, UnlimitedRateWritesJumps) {
  model::Scenario scenario = Example("uturn");
  scenario.field.max_rate.reset();
  KinodynamicPlanner::Options o;
  o.seed = 2;
  const auto r = KinodynamicPlanner(o).Plan(scenario);
  ASSERT_TRUE(r.summary.IsSuccess()) << r.summary.message;
  EXPECT_TRUE(r.schedule.HasJumps());
}

TEST(KinodynamicPlanner, ImpossibleProblemsAreStatuses) {
  // Too short a budget.
  KinodynamicPlanner::Options o;
  o.time_limit = 1e-6;
  const auto late = KinodynamicPlanner(o).Plan(Example("zigzag5"));
  EXPECT_EQ(late.summary.termination, Termination::kTimeLimit);
  EXPECT_TRUE(late.schedule.empty());
  // A start closer to an obstacle than the planner's clearance (valid for the scenario).
  model::Scenario near = Example("obstacle");
  near.start.x = near.obstacles[0].centre.x() - near.obstacles[0].radius - 2e-6;
  const auto blocked = KinodynamicPlanner().Plan(near);
  EXPECT_EQ(blocked.summary.termination, Termination::kInvalidStart);
  EXPECT_NE(blocked.summary.message.find("margin"), std::string::npos) << blocked.summary.message;
  // A waypoint 5 µm from the chamber wall, inside the planner's 13.4 µm margin.
  model::Scenario edge = Example("straight");
  edge.chamber = model::Chamber{-500e-6, 1000e-6, -500e-6, 500e-6};
  edge.waypoints[0].position = Eigen::Vector2d(995e-6, 0.0);
  edge.waypoints[0].radius = 3e-6;
  const auto unreachable = KinodynamicPlanner().Plan(edge);
  EXPECT_EQ(unreachable.summary.termination, Termination::kUnreachableWaypoint);
  EXPECT_NE(unreachable.summary.message.find("waypoints[0]"), std::string::npos);
  // Field bounds that leave no room for a ramp step: E_min = E_max at a fast rate.
  model::Scenario squeezed = Example("straight");
  squeezed.field.min_magnitude = squeezed.field.max_magnitude;
  const auto none = KinodynamicPlanner().Plan(squeezed);
  EXPECT_EQ(none.summary.termination, Termination::kInvalidStart);
  EXPECT_NE(none.summary.message.find("max_V_per_cm"), std::string::npos) << none.summary.message;
  // A bound on the duration no plan of this planner meets (it finds ~20 s on the zigzag; the
  // optimum is 4.76 s).
  // Too long a schedule is re-planned from new seed streams until the time limit.
  model::Scenario rushed = Example("zigzag5");
  rushed.max_duration = 4.0;
  KinodynamicPlanner::Options quick;
  quick.time_limit = 1.0 * kSlowdown;
  const auto over = KinodynamicPlanner(quick).Plan(rushed);
  EXPECT_EQ(over.summary.termination, Termination::kDurationExceeded);
  EXPECT_NE(over.summary.message.find("max_duration_s"), std::string::npos);
  EXPECT_GT(over.summary.attempts, 1);
  EXPECT_TRUE(over.schedule.empty());
}

TEST(Pipeline, OmplThenCollocationIsNeverWorseThanCollocationAlone) {
  for (const char* name : {"zigzag5", "uturn"}) {
    const model::Scenario scenario = Example(name);
    PlanOptions alone;
    alone.method = Method::kCollocation;
    const PlanResult a = Plan(scenario, alone);
    PlanOptions both;
    both.method = Method::kOmplCollocation;
    const PlanResult b = Plan(scenario, both);
    ASSERT_TRUE(a.summary.IsSuccess()) << name;
    ASSERT_TRUE(b.summary.IsSuccess()) << name;
    EXPECT_TRUE(b.verification.passed);
    EXPECT_LE(b.summary.objective, a.summary.objective * (1.0 + 1e-9)) << name;
    ASSERT_TRUE(b.summary.kinodynamic.has_value());
    EXPECT_LT(b.summary.objective, b.summary.kinodynamic->duration) << name;
  }
}

// The wall: collocation from its default guess (a grid path through the gap, pulled taut) and
// collocation warm-started from the planner both get through; the pipeline keeps the better, so
// it is never worse than collocation alone. Measured: collocation alone 2.242 s; the pipeline
// 5 of 5 seeds.
TEST(Pipeline, BothWaysThroughTheWall) {
  const model::Scenario scenario = Example("wall");
  PlanOptions alone;
  alone.method = Method::kCollocation;
  const PlanResult a = Plan(scenario, alone);
  ASSERT_TRUE(a.summary.IsSuccess()) << a.summary.message;
  EXPECT_TRUE(a.verification.passed);
  int solved = 0;
  for (int seed = 1; seed <= 5; ++seed) {
    PlanOptions both;
    both.method = Method::kOmplCollocation;
    both.kinodynamic.seed = seed;
    const PlanResult r = Plan(scenario, both);
    if (!r.summary.IsSuccess()) continue;
    ++solved;
    EXPECT_TRUE(r.verification.passed);
    EXPECT_LE(r.summary.objective, a.summary.objective * (1.0 + 1e-9));
  }
  EXPECT_GE(solved, 4);
}

TEST(Pipeline, ObjectiveOfASchedule) {
  model::Scenario s = Example("straight");
  const model::FieldSchedule ramp({{0.0, {500, 0}}, {2.0, {0, 0}}});
  EXPECT_DOUBLE_EQ(ScheduleObjective(s, ramp), 2.0);
  s.objective = model::Objective::kMinEnergy;
  // ∫₀² (5 (1 − t/2))² dt = 25 · 2/3 (V/cm)²·s.
  EXPECT_NEAR(ScheduleObjective(s, ramp), 25.0 * 2.0 / 3.0, 1e-12);
}

// OMPL's output is chosen per thread: a verbose plan in one thread does not switch on another
// thread's messages (OMPL has one global log level; setting it per plan was a data race).
TEST(OmplMessages, FollowTheVerboseOptionOfTheLoggingThreadOnly) {
  ::testing::internal::CaptureStdout();
  {
    const detail::OmplMessagesForThisThread verbose(true);
    OMPL_INFORM("from the verbose thread");
    std::thread quiet([] { OMPL_INFORM("from another thread"); });
    quiet.join();
    {
      const detail::OmplMessagesForThisThread nested(false);
      OMPL_INFORM("from a quiet scope");
    }
    OMPL_INFORM("verbose again");
  }
  OMPL_INFORM("after the scope");
  const std::string out = ::testing::internal::GetCapturedStdout();
  EXPECT_NE(out.find("Info:    from the verbose thread"), std::string::npos) << out;
  EXPECT_NE(out.find("verbose again"), std::string::npos) << out;
  EXPECT_EQ(out.find("from another thread"), std::string::npos) << out;
  EXPECT_EQ(out.find("from a quiet scope"), std::string::npos) << out;
  EXPECT_EQ(out.find("after the scope"), std::string::npos) << out;
}

TEST(OmplMessages, AQuietPlanPrintsNothing) {
  KinodynamicPlanner::Options o;
  o.verbose = false;
  ::testing::internal::CaptureStdout();
  (void)KinodynamicPlanner(o).Plan(Example("straight"));
  EXPECT_EQ(::testing::internal::GetCapturedStdout(), "");
}

}  // namespace
}  // namespace galvaplan::planners
