// The re-planning problem: built once, re-parameterised, warm-started, within its budget; a
// re-plan joins the schedule it continues within the rate limit.
#include "galvaplan/optimal_control/replanning.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

#include "galvaplan/model/integrators.hpp"
#include "galvaplan/model/route_judge.hpp"
#include "galvaplan/model/scenario_reader.hpp"

namespace galvaplan::optimal_control {
namespace {

using Termination = ReplanningProblem::Summary::Termination;

model::Scenario Example(const std::string& name) {
  return model::ReadScenarioFile(std::string(GALVAPLAN_SOURCE_DIR) + "/examples/scenarios/" + name +
                                 ".yaml");
}

// The zigzag's plan and its overdamped path at 1 ms, to re-plan from.
struct Planned {
  model::Scenario scenario = Example("zigzag5");
  CollocationSolver::Result plan = CollocationSolver().Solve(scenario);
  model::SimulationResult<model::OverdampedDynamics::State> path = [&] {
    model::SimulationOptions so;
    so.duration = plan.schedule.Duration();
    so.output_interval = 1e-3;
    return model::AdaptiveIntegrator(model::OverdampedDynamics(scenario.cell))
        .Simulate({scenario.start.x, scenario.start.y, scenario.start.heading}, plan.schedule, so);
  }();

  // The start state at t and the waypoints not yet reached there.
  std::pair<StartState, std::vector<model::Waypoint>> At(double t) const {
    const auto i = static_cast<std::size_t>(std::lround(t / 1e-3));
    model::WaypointSequence reached(scenario.waypoints);
    for (std::size_t k = 0; k <= i; ++k)
      reached.Add(path.times[k], model::PoseOf(path.states[k]));
    StartState start;
    start.pose = model::PoseOf(path.states[i]);
    start.field = plan.schedule.FieldAt(path.times[i]);
    start.time = path.times[i];
    return {start, std::vector<model::Waypoint>(scenario.waypoints.begin() + reached.next(),
                                                scenario.waypoints.end())};
  }
};

const Planned& Zigzag() {
  static const Planned planned;
  return planned;
}

TEST(ReplanningProblem, AReplanJoinsTheScheduleItContinuesWithinTheRateLimit) {
  const Planned& p = Zigzag();
  ASSERT_TRUE(p.plan.summary.IsSuccess());
  ReplanningProblem problem(p.scenario);
  problem.Seed(0.0, p.plan.schedule);
  for (double t : {0.6, 1.7, 2.9}) {
    const auto [start, ahead] = p.At(t);
    const auto r = problem.Solve(start, ahead);
    ASSERT_TRUE(r.summary.IsSuccess()) << t << ": " << r.summary.message;
    EXPECT_TRUE(r.summary.warm_started);
    // The first row is the field applied at the join; from there the rate limit holds.
    EXPECT_EQ(r.schedule.rows().front().field, *start.field);
    EXPECT_LE(model::PeakRate(r.schedule).rate, *p.scenario.field.max_rate * (1 + 1e-6));
    EXPECT_TRUE(r.verification.passed);
    // The rest of an optimal plan, re-planned from its own state, is about as long (the plans
    // differ by the mesh: 20 intervals per remaining leg against the whole route's).
    EXPECT_NEAR(r.schedule.Duration(), p.plan.schedule.Duration() - start.time, 0.05);
  }
}

TEST(ReplanningProblem, KeepsItsStructureAndBuildsOnlyForANewOne) {
  const Planned& p = Zigzag();
  ReplanningProblem problem(p.scenario);
  problem.Seed(0.0, p.plan.schedule);
  const auto [a, ahead_a] = p.At(0.3);
  const auto [b, ahead_b] = p.At(0.4);
  ASSERT_EQ(ahead_a.size(), ahead_b.size());
  const auto first = problem.Solve(a, ahead_a);
  const auto second = problem.Solve(b, ahead_b);
  EXPECT_TRUE(first.summary.built);
  EXPECT_FALSE(second.summary.built);
  EXPECT_EQ(problem.structures(), 1);
  const auto [c, ahead_c] = p.At(3.4);  // fewer waypoints ahead: another structure
  ASSERT_LT(ahead_c.size(), ahead_a.size());
  EXPECT_TRUE(problem.Solve(c, ahead_c).summary.built);
  EXPECT_EQ(problem.structures(), 2);
}

// With the cell's sway in the start state the re-plan is made and verified on the swaying model
// (another structure: node times are variables), with the start field held at the join; the
// sway-free re-plan from the same state misses on that model, and a new phase re-uses the
// structure.
TEST(ReplanningProblem, AStartWithTheSwayIsPlannedOnTheSwayingModel) {
  const model::Scenario s = Example("turn90");
  const CollocationSolver::Result plan = CollocationSolver().Solve(s);
  ASSERT_TRUE(plan.summary.IsSuccess());
  ReplanningProblem problem(s);
  problem.Seed(0.0, plan.schedule);
  StartState start;
  start.pose = s.start;
  start.field = plan.schedule.FieldAt(0.0);
  const auto plain = problem.Solve(start, s.waypoints);
  ASSERT_TRUE(plain.summary.IsSuccess()) << plain.summary.message;
  for (double phase : {0.5, 2.5}) {
    start.sway = model::SwayParameters{};
    start.sway->phase = phase;
    ReplanningProblem::Budget budget;
    budget.max_iterations = 300;  // from a sway-free seed: more than the default 100
    const auto swaying = problem.Solve(start, s.waypoints, budget);
    ASSERT_TRUE(swaying.summary.IsSuccess()) << phase << ": " << swaying.summary.message;
    EXPECT_EQ(swaying.schedule.rows().front().field, *start.field);
    model::Scenario world = s;
    world.start_field = start.field;
    world.planned_sway = start.sway;
    EXPECT_TRUE(model::VerifySchedule(world, swaying.schedule).passed) << phase;
    EXPECT_FALSE(model::VerifySchedule(world, plain.schedule).passed) << phase;
  }
  EXPECT_EQ(problem.structures(), 2);
}

// The cell is a parameter, not part of the structure: a re-plan for a slower cell re-uses the
// structure, is verified on that cell, and is as much longer as the cell is slower. The
// reference is a time rescaling: f0n × 0.8 makes the propulsion and the torque 0.8 times as
// large (Eqs. 5, 6), so ẋ = 0.8 f(x, E) and the optimum is the same path swum 1/0.8 times as
// long — without the rate limit, which is in real time and would not rescale.
TEST(ReplanningProblem, ACellInTheStartReParameterisesTheProblem) {
  model::Scenario s = Example("straight");
  s.field.max_rate.reset();
  ReplanningProblem problem(s);
  StartState start;
  start.pose = s.start;
  ReplanningProblem::Budget budget;
  budget.max_iterations = 1000;  // without the rate limit the field swings freely: more than 100
  const auto nominal = problem.Solve(start, s.waypoints, budget);
  ASSERT_TRUE(nominal.summary.IsSuccess()) << nominal.summary.message;
  model::CellParameters slower = s.cell;
  slower.f0n *= 0.8;
  start.cell = slower;
  const auto replanned = problem.Solve(start, s.waypoints, budget);
  ASSERT_TRUE(replanned.summary.IsSuccess()) << replanned.summary.message;
  EXPECT_FALSE(replanned.summary.built);
  EXPECT_EQ(problem.structures(), 1);
  model::Scenario world = s;
  world.cell = slower;
  EXPECT_TRUE(model::VerifySchedule(world, replanned.schedule).passed);
  // The nominal plan is too short for the slower cell: it stops short of the waypoint.
  EXPECT_FALSE(model::VerifySchedule(world, nominal.schedule).passed);
  // Both solves stop at the re-plan's tolerance (1e-5) on the same mesh: well within 0.5 %.
  constexpr double kScalingTolerance = 5e-3;
  EXPECT_NEAR(replanned.schedule.Duration() / nominal.schedule.Duration(), 1.0 / 0.8,
              kScalingTolerance);
  // An invalid cell is a status naming it, not an exception.
  model::CellParameters broken = s.cell;
  broken.half_width = 2.0 * broken.half_length;
  start.cell = broken;
  const auto refused = problem.Solve(start, s.waypoints);
  EXPECT_EQ(refused.summary.termination, Termination::kInvalidProblem);
  EXPECT_NE(refused.summary.message.find("cell."), std::string::npos) << refused.summary.message;
}

TEST(ReplanningProblem, TheWarmStartTakesFewerIterationsThanTheDefaultGuess) {
  const Planned& p = Zigzag();
  const auto [start, ahead] = p.At(1.1);
  ReplanningProblem warm(p.scenario), cold(p.scenario);
  warm.Seed(0.0, p.plan.schedule);
  ReplanningProblem::Budget budget;
  budget.max_iterations = 300;
  const auto w = warm.Solve(start, ahead, budget);
  const auto c = cold.Solve(start, ahead, budget);
  ASSERT_TRUE(w.summary.IsSuccess());
  EXPECT_TRUE(w.summary.warm_started);
  EXPECT_FALSE(c.summary.warm_started);
  EXPECT_LT(w.summary.iterations, c.summary.iterations);
}

TEST(ReplanningProblem, TheBudgetStopsASolveAndSaysWhy) {
  const Planned& p = Zigzag();
  const auto [start, ahead] = p.At(0.8);
  ReplanningProblem problem(p.scenario);  // no seed: from the default guess, many iterations
  ReplanningProblem::Budget budget;
  budget.wall_time = 0.0;
  EXPECT_EQ(problem.Solve(start, ahead, budget).summary.termination, Termination::kDeadline);
  budget.wall_time.reset();
  std::atomic<bool> cancel{true};
  budget.cancel = &cancel;
  EXPECT_EQ(problem.Solve(start, ahead, budget).summary.termination, Termination::kCancelled);
  budget.cancel = nullptr;
  budget.max_iterations = 2;
  const auto capped = problem.Solve(start, ahead, budget);
  EXPECT_EQ(capped.summary.termination, Termination::kIterationLimit);
  EXPECT_EQ(capped.summary.iterations, 2);
  budget.max_iterations = 0;
  EXPECT_THROW((void)problem.Solve(start, ahead, budget), std::invalid_argument);
}

TEST(ReplanningProblem, ABadStartIsAStatus) {
  const Planned& p = Zigzag();
  ReplanningProblem problem(p.scenario);
  StartState outside;
  outside.pose = {-5e-3, 0.0, 0.0};  // beyond the chamber's x_min
  const auto r = problem.Solve(outside, p.scenario.waypoints);
  EXPECT_EQ(r.summary.termination, Termination::kInvalidProblem);
  EXPECT_NE(r.summary.message.find("start"), std::string::npos);
  StartState weak = p.At(1.0).first;
  weak.field = model::FieldVector(10.0, 0.0);  // below E_min
  EXPECT_EQ(problem.Solve(weak, p.At(1.0).second).summary.termination,
            Termination::kInvalidProblem);
  EXPECT_EQ(problem.Solve(p.At(1.0).first, {}).summary.termination, Termination::kInvalidProblem);
}

TEST(ReplanningProblem, TheSameInputsGiveTheSameSchedule) {
  const Planned& p = Zigzag();
  const auto [start, ahead] = p.At(2.2);
  ReplanningProblem a(p.scenario), b(p.scenario);
  a.Seed(0.0, p.plan.schedule);
  b.Seed(0.0, p.plan.schedule);
  const auto ra = a.Solve(start, ahead), rb = b.Solve(start, ahead);
  ASSERT_EQ(ra.schedule.rows().size(), rb.schedule.rows().size());
  for (std::size_t i = 0; i < ra.schedule.rows().size(); ++i) {
    EXPECT_EQ(ra.schedule.rows()[i].time, rb.schedule.rows()[i].time);
    EXPECT_EQ(ra.schedule.rows()[i].field, rb.schedule.rows()[i].field);
  }
}

// y [m] where the verified path crosses x = 1 mm (the obstacle example's disc centre).
double YAtTheObstacle(const model::VerificationReport& v) {
  double y = 0.0, nearest = std::numeric_limits<double>::infinity();
  for (const auto& state : v.trajectory.states) {
    if (std::abs(state[0] - 1e-3) < nearest) {
      nearest = std::abs(state[0] - 1e-3);
      y = state[1];
    }
  }
  return y;
}

// The obstacle example from its start with the cell heading 40° right of the goal: the segment
// to the goal runs through the disc's centre, so the default guess goes round the left and the
// solve keeps that side. With try_other_side the second solve, round the right where the cell
// already heads, is shorter and is the one returned, verified; a start from which nothing is in
// the way (past the disc) is solved once, to the same schedule as without the option.
TEST(ReplanningProblem, TriesTheOtherSideOfAnObstacleAndReturnsTheShorterPlan) {
  const model::Scenario s = Example("obstacle");
  StartState start;
  start.pose = s.start;
  start.pose.heading = -40.0 * std::numbers::pi / 180.0;
  ReplanningProblem::Budget budget;
  budget.max_iterations = 300;  // cold solves, from the default guess
  ReplanningProblem::Options both_sides;
  both_sides.try_other_side = true;
  ReplanningProblem plain(s), both(s, both_sides);
  const auto one = plain.Solve(start, s.waypoints, budget);
  const auto two = both.Solve(start, s.waypoints, budget);
  ASSERT_TRUE(one.summary.IsSuccess()) << one.summary.message;
  ASSERT_TRUE(two.summary.IsSuccess()) << two.summary.message;
  EXPECT_FALSE(one.summary.other_side_tried);
  EXPECT_TRUE(two.summary.other_side_tried);
  EXPECT_TRUE(two.summary.other_side);
  EXPECT_GT(YAtTheObstacle(one.verification), s.obstacles[0].radius);
  EXPECT_LT(YAtTheObstacle(two.verification), -s.obstacles[0].radius);
  EXPECT_LT(two.schedule.Duration(), one.schedule.Duration());
  EXPECT_GT(two.summary.iterations, one.summary.iterations);  // both solves counted

  StartState past = start;
  past.pose = {1400e-6, 100e-6, 0.0};
  ReplanningProblem plain_past(s), both_past(s, both_sides);
  const auto a = plain_past.Solve(past, s.waypoints, budget);
  const auto b = both_past.Solve(past, s.waypoints, budget);
  ASSERT_TRUE(b.summary.IsSuccess()) << b.summary.message;
  EXPECT_FALSE(b.summary.other_side_tried);
  ASSERT_EQ(a.schedule.rows().size(), b.schedule.rows().size());
  for (std::size_t i = 0; i < a.schedule.rows().size(); ++i) {
    EXPECT_EQ(a.schedule.rows()[i].field, b.schedule.rows()[i].field);
  }
}

// The two sides solved at once (concurrent_sides) give the sequential result bit for bit, under
// an iteration cap: the same schedule, objective, iteration count and side, from the same start,
// on a first call (the twin built) and on a second from another start (the twin re-used and
// re-parameterised). A start past the disc has no second solve, with the option or without.
TEST(ReplanningProblem, SolvesBothSidesAtOnceToTheSequentialResult) {
  const model::Scenario s = Example("obstacle");
  ReplanningProblem::Budget budget;
  budget.max_iterations = 300;
  ReplanningProblem::Options sequential;
  sequential.try_other_side = true;
  ReplanningProblem::Options concurrent = sequential;
  concurrent.concurrent_sides = true;
  ReplanningProblem one(s, sequential), two(s, concurrent);
  for (const double heading_deg : {-40.0, 35.0}) {
    StartState start;
    start.pose = s.start;
    start.pose.heading = heading_deg * std::numbers::pi / 180.0;
    const auto a = one.Solve(start, s.waypoints, budget);
    const auto b = two.Solve(start, s.waypoints, budget);
    ASSERT_TRUE(a.summary.other_side_tried) << heading_deg;
    EXPECT_TRUE(b.summary.other_side_tried) << heading_deg;
    EXPECT_FALSE(a.summary.other_side_concurrent) << heading_deg;
    EXPECT_TRUE(b.summary.other_side_concurrent) << heading_deg;
    EXPECT_EQ(a.summary.termination, b.summary.termination) << heading_deg;
    EXPECT_EQ(a.summary.other_side, b.summary.other_side) << heading_deg;
    EXPECT_EQ(a.summary.iterations, b.summary.iterations) << heading_deg;
    EXPECT_EQ(a.summary.objective, b.summary.objective) << heading_deg;
    ASSERT_EQ(a.schedule.rows().size(), b.schedule.rows().size()) << heading_deg;
    for (std::size_t i = 0; i < a.schedule.rows().size(); ++i) {
      EXPECT_EQ(a.schedule.rows()[i].time, b.schedule.rows()[i].time);
      EXPECT_EQ(a.schedule.rows()[i].field, b.schedule.rows()[i].field);
    }
  }
  StartState past;
  past.pose = {1400e-6, 100e-6, 0.0};
  EXPECT_FALSE(two.Solve(past, s.waypoints, budget).summary.other_side_tried);
  // Cancelled before it starts: both solves stop, and the status says so.
  const std::atomic<bool> cancel{true};
  ReplanningProblem::Budget cancelled = budget;
  cancelled.cancel = &cancel;
  StartState start;
  start.pose = s.start;
  start.pose.heading = -40.0 * std::numbers::pi / 180.0;
  ReplanningProblem three(s, concurrent);
  EXPECT_EQ(three.Solve(start, s.waypoints, cancelled).summary.termination,
            ReplanningProblem::Summary::Termination::kCancelled);
}

// turn90 as a re-planner plans it (a reserve: half-size disc, a cell that turns 0.9 times as
// fast, 70 % of the rate, |E| ≥ 0.6 E_max), a cell swaying with phase `phase` (no noise), and
// the swaying plan from the start, 5 V/cm toward +Y.
struct SwayingTurn {
  model::Scenario scenario = [] {
    model::Scenario s = Example("turn90");
    for (model::Waypoint& w : s.waypoints)
      w.radius *= 0.5;
    s.cell.delta /= 0.9;
    *s.field.max_rate *= 0.7;
    s.field.min_magnitude = std::max(s.field.min_magnitude, 0.6 * s.field.max_magnitude);
    return s;
  }();
  StartState start;
  explicit SwayingTurn(double phase) {
    start.pose = scenario.start;
    start.field = scenario.field.max_magnitude * model::FieldVector(0.0, 1.0);
    model::SwayParameters sway;
    sway.noise_magnitude = 0.0;
    sway.phase = phase;
    start.sway = sway;
  }
  // Where the cell is `dt` into `schedule` from `from` on the swaying overdamped model: the
  // start state there (the field the schedule applies then, the phase moved on by dt).
  StartState After(const StartState& from, const model::FieldSchedule& schedule, double dt) const {
    const model::SwayPath path(*from.sway, 0.0, 0);
    model::SimulationOptions so;
    so.duration = dt;
    so.output_interval = 1e-3;
    const auto run =
        model::AdaptiveIntegrator(model::OverdampedDynamics(scenario.cell))
            .Simulate({from.pose.x, from.pose.y, from.pose.heading}, schedule, so, &path);
    const auto& x = run.states.back();
    StartState next = from;
    next.pose = {x[0], x[1], x[2]};
    next.field = schedule.FieldAt(dt);
    next.time = from.time + dt;
    next.sway->phase =
        std::remainder(from.sway->phase + from.sway->angular_velocity / from.sway->amplitude_x * dt,
                       2.0 * std::numbers::pi);
    return next;
  }
};

// Bellman on the swaying model: the rest of an optimal plan, re-planned from the plan's own
// state every 0.1 s, arrives when the plan does. (So a re-planner whose successive plans
// arrive later and later is losing that time in the loop, not in the planner: docs/control.md.)
TEST(ReplanningProblem, ASwayingPlanReplannedFromItsOwnStateArrivesWhenItDoes) {
  // The re-plans differ from the plan by the mesh alone: 20 intervals over a shorter horizon
  // (measured: within 8 ms on this route).
  constexpr double kMeshTolerance = 0.015;  // [s]
  SwayingTurn turn(0.5);
  ReplanningProblem problem(turn.scenario);
  ReplanningProblem::Budget budget;
  budget.max_iterations = 300;  // the first solve is cold
  auto plan = problem.Solve(turn.start, turn.scenario.waypoints, budget);
  ASSERT_TRUE(plan.summary.IsSuccess()) << plan.summary.message;
  const double arrival = plan.schedule.Duration();
  StartState start = turn.start;
  for (int k = 1; k <= 5; ++k) {
    start = turn.After(start, plan.schedule, 0.1);
    plan = problem.Solve(start, turn.scenario.waypoints, budget);
    ASSERT_TRUE(plan.summary.IsSuccess()) << k << ": " << plan.summary.message;
    EXPECT_TRUE(plan.summary.warm_started) << k;
    EXPECT_NEAR(start.time + plan.schedule.Duration(), arrival, kMeshTolerance) << k;
  }
}

// A previous solution that, shifted and re-simulated from a start beside its path, passes the
// disc by seeds the solve only within warm_start_capture; the solve from it converges
// to a verified plan.
TEST(ReplanningProblem, AWarmStartThatPassesTheDiscByWithinTheCaptureSeedsTheSolve) {
  SwayingTurn turn(0.5);
  ReplanningProblem::Budget budget;
  budget.max_iterations = 300;
  ReplanningProblem::Options captured;
  captured.warm_start_capture = 300e-6;
  ReplanningProblem strict(turn.scenario), loose(turn.scenario, captured);
  const auto a = strict.Solve(turn.start, turn.scenario.waypoints, budget);
  const auto b = loose.Solve(turn.start, turn.scenario.waypoints, budget);
  ASSERT_TRUE(a.summary.IsSuccess()) << a.summary.message;
  ASSERT_TRUE(b.summary.IsSuccess()) << b.summary.message;
  StartState off = turn.After(turn.start, a.schedule, 0.1);
  off.pose.x += 80e-6;  // the cell 80 µm beside the plan's path (the field keeps its heading)
  const auto c = strict.Solve(off, turn.scenario.waypoints, budget);
  const auto d = loose.Solve(off, turn.scenario.waypoints, budget);
  EXPECT_FALSE(c.summary.warm_started);
  EXPECT_TRUE(d.summary.warm_started);
  ASSERT_TRUE(d.summary.IsSuccess()) << d.summary.message;
  EXPECT_TRUE(d.verification.passed);

  ReplanningProblem::Options bad;
  bad.warm_start_capture = -1e-6;
  EXPECT_THROW(ReplanningProblem(turn.scenario, bad), std::invalid_argument);
}

}  // namespace
}  // namespace galvaplan::optimal_control
