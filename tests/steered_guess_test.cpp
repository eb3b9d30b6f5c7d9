// The steered initial guess: a feedback law's schedule, checked on the full model by the
// scenario's verification (field bounds, rate limit, waypoints), and its use by the solver.
#include "steered_guess.hpp"

#include <gtest/gtest.h>

#include <string>

#include "galvaplan/model/analysis.hpp"
#include "galvaplan/model/scenario_reader.hpp"
#include "galvaplan/model/verification.hpp"
#include "galvaplan/optimal_control/collocation.hpp"

namespace galvaplan::optimal_control {
namespace {

using Options = CollocationSolver::Options;
using Termination = CollocationSolver::Summary::Termination;

model::Scenario Example(const std::string& name) {
  return model::ReadScenarioFile(std::string(GALVAPLAN_SOURCE_DIR) + "/examples/scenarios/" + name);
}

// A mean speed above 1.1 × the aligned cruise is out of reach for a law that swims aligned
// (1.0 ×); on the 70° arcs the cell makes 1.99 ×, less in the swings between them (1.18–1.65 ×
// on the six examples when written; the wall 1.37 ×).
constexpr double kOffAxisGain = 1.1;

// The solver's defaults, which the law is called with.
const Options kDefaults{};

std::optional<model::FieldSchedule> Steer(const model::Scenario& s, std::string* why = nullptr) {
  return detail::SteeredSchedule(s, kDefaults.waypoint_margin, kDefaults.obstacle_margin,
                                 kDefaults.chamber_margin, why);
}

// The law aims at discs shrunk by waypoint_margin on the overdamped model; the full model lags
// it by ≲ 0.5 µm (Sec. 2.5), well inside that margin, so the full-model verification — an
// independent integrator and model — must pass, rate limit and field bounds included.
class SteeredGuessOnExample : public ::testing::TestWithParam<const char*> {};

TEST_P(SteeredGuessOnExample, ReachesEveryWaypointWithinTheFieldLimits) {
  model::Scenario s = Example(GetParam());
  for (model::Waypoint& w : s.waypoints)
    w.heading.reset();  // the law ignores heading windows
  const auto schedule = Steer(s);
  ASSERT_TRUE(schedule.has_value());
  const model::VerificationReport report = model::VerifySchedule(s, *schedule);
  EXPECT_TRUE(report.passed) << report.FullReport();
  ASSERT_TRUE(s.field.max_rate.has_value());
  EXPECT_LE(report.peak_rate, *s.field.max_rate * (1.0 + 1e-9));
  // The law's point: the field well off the heading, where the cell swims up to twice as fast
  // as aligned (Fig. 5: 1,588 against 800 µm/s at 5 V/cm). Its mean speed over the path, swings
  // included, must beat the aligned cruise clearly.
  const auto& traj = report.trajectory;
  double length = 0.0;
  for (std::size_t i = 1; i < traj.states.size(); ++i)
    length += (traj.states[i].head<2>() - traj.states[i - 1].head<2>()).norm();
  const double cruise = model::TerminalSpeed(s.cell, 0.0, s.field.max_magnitude);
  EXPECT_GT(length / traj.times.back(), kOffAxisGain * cruise);
}

// The obstacle example: round the disc through the straight legs' corner; the wall: through the
// gap along the grid path's corners (their gates, and the look ahead to the next corner); clear
// of the discs either way (the verification checks the obstacles too).
INSTANTIATE_TEST_SUITE_P(Examples, SteeredGuessOnExample,
                         ::testing::Values("straight.yaml", "turn90.yaml", "uturn.yaml",
                                           "zigzag5.yaml", "obstacle.yaml", "wall.yaml"));

TEST(SteeredGuess, WithoutARateLimitTheFieldMayJump) {
  model::Scenario s = Example("turn90.yaml");
  s.field.max_rate.reset();
  const auto schedule = Steer(s);
  ASSERT_TRUE(schedule.has_value());
  EXPECT_TRUE(model::VerifySchedule(s, *schedule).passed);
}

TEST(SteeredGuess, GivesWayAtWallsAndObstaclesAndSaysWhere) {
  std::string why;
  EXPECT_FALSE(Steer(Example("narrow_chamber.yaml"), &why).has_value());
  EXPECT_NE(why.find("leaves the chamber"), std::string::npos) << why;
  // A disc 20 µm ahead of the start: the first step (~30 µm) runs into it.
  model::Scenario s = Example("straight.yaml");
  s.obstacles.push_back({Eigen::Vector2d(60e-6, 0.0), 40e-6});
  EXPECT_FALSE(Steer(s, &why).has_value());
  EXPECT_NE(why.find("enters obstacle 0"), std::string::npos) << why;
}

TEST(SteeredGuess, RefusesALoop) {
  // 621 µm away, 92° to the left: inside the circle of the 70° arcs (radius ~370 µm), so the law
  // reaches it only the long way round — a loop, which leads Ipopt to slower optima.
  model::Scenario s = Example("straight.yaml");
  s.waypoints[0].position = {-20e-6, 621e-6};
  s.waypoints[0].radius = 40e-6;
  std::string why;
  EXPECT_FALSE(Steer(s, &why).has_value());
  EXPECT_EQ(why, "it loops on leg 0");
  // Still solved, from the straight legs.
  const auto r = CollocationSolver().Solve(s);
  EXPECT_TRUE(r.summary.IsSuccess()) << r.summary.FullReport();
  EXPECT_NE(r.summary.message.find("no steered guess (it loops on leg 0)"), std::string::npos)
      << r.summary.message;
}

TEST(SteeredGuess, MissesAWaypointBeyondTheTimeBound) {
  model::Scenario s = Example("straight.yaml");
  s.max_duration = 0.3;  // 1 mm in 0.3 s: beyond even the off-axis speed (~1.6 mm/s)
  std::string why;
  EXPECT_FALSE(Steer(s, &why).has_value());
  EXPECT_EQ(why, "it misses waypoint 0");
}

TEST(CollocationSolver, SteeredGuessIsTheDefaultAndSolvesTheZigzag) {
  const model::Scenario s = Example("zigzag5.yaml");
  EXPECT_EQ(Options{}.initial_guess, Options::InitialGuess::kSteered);
  const auto r = CollocationSolver().Solve(s);
  EXPECT_TRUE(r.summary.IsSuccess()) << r.summary.FullReport();
  EXPECT_TRUE(r.verification.passed);
  EXPECT_EQ(r.summary.message.find("steered"), std::string::npos) << r.summary.message;
}

// The scenario solved from the steered guess and from the straight legs: both must succeed, the
// steered one (used, not given way) in under 4/5 of the iterations (deterministic: same inputs,
// same iterations) and on an optimum no slower (1 % tolerance: the objective is flat near it).
// The margin was 3/4 until the straight legs' field moved off E_max (to 0.8 E_max), which took
// the straight run from them 56 → 47 iterations (the steered guess: 35) and the wall 99 → 62 (42).
void ExpectSteeredBeatsStraightLegs(const model::Scenario& s, int max_solves) {
  Options o;
  o.initial_guess = Options::InitialGuess::kStraightLegs;
  const auto straight = CollocationSolver(o).Solve(s);
  o.initial_guess = Options::InitialGuess::kSteered;
  const auto steered = CollocationSolver(o).Solve(s);
  ASSERT_TRUE(straight.summary.IsSuccess()) << straight.summary.FullReport();
  ASSERT_TRUE(steered.summary.IsSuccess()) << steered.summary.FullReport();
  EXPECT_EQ(steered.summary.message.find("steered"), std::string::npos) << steered.summary.message;
  EXPECT_LE(steered.summary.solves, max_solves);
  EXPECT_LT(5 * steered.summary.iterations, 4 * straight.summary.iterations);
  EXPECT_LT(steered.summary.duration, straight.summary.duration * 1.01);
}

// 35 against 47 iterations (56 when written, with the straight legs' field at E_max).
TEST(CollocationSolver, SteeredGuessNeedsFewerIterationsOnTheStraightLeg) {
  ExpectSteeredBeatsStraightLegs(Example("straight.yaml"), 1);
}

TEST(CollocationSolver, SteeredGuessGivesWayToTheStraightLegs) {
  Options o;
  o.initial_guess = Options::InitialGuess::kSteered;
  const auto r = CollocationSolver(o).Solve(Example("narrow_chamber.yaml"));
  EXPECT_TRUE(r.summary.IsSuccess()) << r.summary.FullReport();
  EXPECT_EQ(r.summary.message.rfind("no steered guess (its path leaves the chamber", 0), 0u)
      << r.summary.message;
}

// Round the wall from the law's guess: one solve, and far fewer iterations than from the grid
// path (42 against 99 in two solves when written; without the corners' gates or the look ahead
// the law ran into the discs and gave way).
TEST(CollocationSolver, SteeredGuessLeadsRoundTheWall) {
  ExpectSteeredBeatsStraightLegs(Example("wall.yaml"), 1);
}

TEST(CollocationSolver, FailedSolveFromTheSteeredGuessRetriesFromTheStraightLegs) {
  Options o;
  o.initial_guess = Options::InitialGuess::kSteered;
  o.max_iterations = 5;  // neither guess converges in 5 iterations
  const auto r = CollocationSolver(o).Solve(Example("straight.yaml"));
  EXPECT_EQ(r.summary.termination, Termination::kIterationLimit);
  EXPECT_EQ(r.summary.solves, 2);
  EXPECT_EQ(r.summary.iterations, 10);
  EXPECT_EQ(r.summary.message.rfind("the steered guess ended in iteration_limit; from the "
                                    "straight legs: ",
                                    0),
            0u)
      << r.summary.message;
  // Each solve is recorded: the steered guess, then the straight legs on the same mesh.
  ASSERT_EQ(r.summary.attempts.size(), 2u);
  EXPECT_EQ(r.summary.attempts[0].guess, "steered");
  EXPECT_EQ(r.summary.attempts[1].guess, "straight legs");
  for (const auto& a : r.summary.attempts) {
    EXPECT_EQ(a.iterations, 5);
    EXPECT_EQ(a.termination, Termination::kIterationLimit);
    EXPECT_EQ(a.intervals, r.summary.attempts[0].intervals);
  }
}

// A solve that refines its mesh records the refinements after the first solve.
TEST(CollocationSolver, EveryAttemptIsRecordedInTheSummary) {
  const auto r = CollocationSolver().Solve(Example("zigzag5.yaml"));
  ASSERT_TRUE(r.summary.IsSuccess()) << r.summary.message;
  ASSERT_EQ(static_cast<int>(r.summary.attempts.size()), r.summary.solves);
  EXPECT_EQ(r.summary.attempts.front().guess, "steered");
  int iterations = 0;
  for (std::size_t i = 0; i < r.summary.attempts.size(); ++i) {
    iterations += r.summary.attempts[i].iterations;
    if (i > 0) {
      EXPECT_EQ(r.summary.attempts[i].guess, "refined");
    }
  }
  EXPECT_EQ(iterations, r.summary.iterations);
  EXPECT_EQ(r.summary.attempts.back().intervals, r.summary.intervals);
  EXPECT_EQ(r.summary.attempts.back().termination, Termination::kSuccess);
  EXPECT_NE(r.summary.FullReport().find("solve 1: from steered"), std::string::npos);
}

TEST(CollocationSolver, InitialGuessOptionIsValidated) {
  Options o;
  o.initial_guess = static_cast<Options::InitialGuess>(7);
  EXPECT_NE(o.ValidationError().find("initial_guess"), std::string::npos);
}

}  // namespace
}  // namespace galvaplan::optimal_control
