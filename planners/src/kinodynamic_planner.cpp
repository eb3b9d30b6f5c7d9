#include "galvaplan/planners/kinodynamic_planner.hpp"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include <ompl/base/PlannerData.h>
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/objectives/PathLengthOptimizationObjective.h>
#include <ompl/control/PathControl.h>
#include <ompl/control/planners/est/EST.h>
#include <ompl/control/planners/kpiece/KPIECE1.h>
#include <ompl/control/planners/pdst/PDST.h>
#include <ompl/control/planners/rrt/RRT.h>
#include <ompl/control/planners/sst/SST.h>
#include <ompl/datastructures/NearestNeighborsLinear.h>

#include "field_ramp.hpp"
#include "galvaplan/model/units.hpp"
#include "ompl_messages.hpp"
#include "planning_space.hpp"

namespace galvaplan::planners {
namespace {

using Algorithm = KinodynamicPlanner::Options::Algorithm;
using Termination = KinodynamicPlanner::Summary::Termination;
using Clock = std::chrono::steady_clock;
namespace ob = detail::ob;
namespace oc = detail::oc;

// OMPL's planners keep their random generator protected; these set its seed.
template <typename Planner>
class Seeded : public Planner {
 public:
  Seeded(const oc::SpaceInformationPtr& si, std::uint32_t seed) : Planner(si) {
    this->rng_.setLocalSeed(seed);
  }
};

// The planner, seeded, with its problem set (setNearestNeighbors runs setup(), which for SST
// needs the problem definition already).
// OMPL 1.5's SST deletes its witnesses without freeing the state and control each allocated
// (Witness(si) : Motion(si); ~Motion() is empty): 16 bytes a witness leak, found by LeakSanitizer.
// This subclass frees them before SST's destructor deletes the witnesses.
class SeededSST : public Seeded<oc::SST> {
 public:
  using Seeded<oc::SST>::Seeded;
  ~SeededSST() override {
    if (!witnesses_) return;
    std::vector<Motion*> witnesses;
    witnesses_->list(witnesses);
    for (Motion* w : witnesses) {
      if (w->state_) si_->freeState(w->state_);
      if (w->control_) siC_->freeControl(w->control_);
      w->state_ = nullptr;
      w->control_ = nullptr;
    }
  }
};

ob::PlannerPtr MakePlanner(const KinodynamicPlanner::Options& o, const oc::SpaceInformationPtr& si,
                           const ob::ProblemDefinitionPtr& pdef, std::uint32_t seed) {
  switch (o.algorithm) {
    case Algorithm::kRRT: {
      auto p = std::make_shared<Seeded<oc::RRT>>(si, seed);
      p->setProblemDefinition(pdef);
      p->setGoalBias(o.goal_bias);
      p->setNearestNeighbors<ompl::NearestNeighborsLinear>();  // the distance is asymmetric
      return p;
    }
    case Algorithm::kKPIECE1: {
      auto p = std::make_shared<Seeded<oc::KPIECE1>>(si, seed);
      p->setProblemDefinition(pdef);
      p->setGoalBias(std::max(o.goal_bias, 0.05));
      return p;
    }
    case Algorithm::kSST: {
      auto p = std::make_shared<SeededSST>(si, seed);
      p->setProblemDefinition(pdef);
      p->setGoalBias(o.goal_bias);
      p->setNearestNeighbors<ompl::NearestNeighborsLinear>();
      return p;
    }
    case Algorithm::kEST: {
      auto p = std::make_shared<Seeded<oc::EST>>(si, seed);
      p->setProblemDefinition(pdef);
      p->setGoalBias(o.goal_bias);
      return p;
    }
    case Algorithm::kPDST: {
      auto p = std::make_shared<Seeded<oc::PDST>>(si, seed);
      p->setProblemDefinition(pdef);
      p->setGoalBias(o.goal_bias);
      return p;
    }
  }
  throw std::logic_error("unknown planner algorithm");
}

std::string Seconds(double s) {
  std::ostringstream os;
  os.precision(4);
  os << s << " s";
  return os.str();
}

}  // namespace

std::string KinodynamicPlanner::Options::ValidationError() const {
  auto finite_positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (!finite_positive(time_limit)) return "time_limit must be finite and > 0 s";
  if (max_iterations_per_leg < 0) return "max_iterations_per_leg must be >= 0";
  if (!finite_positive(propagation_step) || propagation_step > 0.1) {
    return "propagation_step must be in (0, 0.1] s";
  }
  if (min_control_steps < 1) return "min_control_steps must be >= 1";
  if (max_control_steps < min_control_steps || max_control_steps > 10000) {
    return "max_control_steps must be in [min_control_steps, 10000]";
  }
  if (steering_candidates < 1 || steering_candidates > 1000) {
    return "steering_candidates must be in [1, 1000]";
  }
  if (!(goal_bias >= 0.0 && goal_bias <= 1.0)) return "goal_bias must be in [0, 1]";
  if (initial_field_directions < 1 || initial_field_directions > 360) {
    return "initial_field_directions must be in [1, 360]";
  }
  if (!(waypoint_margin >= 0.0 && waypoint_margin < 1.0)) {
    return "waypoint_margin must be in [0, 1)";
  }
  if (!(clearance >= 0.0 && std::isfinite(clearance))) return "clearance must be finite and >= 0 m";
  return {};
}

void KinodynamicPlanner::Options::Validate() const {
  const std::string e = ValidationError();
  if (!e.empty()) throw std::invalid_argument("KinodynamicPlanner::Options: " + e);
}

const char* AlgorithmName(Algorithm algorithm) {
  switch (algorithm) {
    case Algorithm::kRRT:
      return "rrt";
    case Algorithm::kKPIECE1:
      return "kpiece1";
    case Algorithm::kSST:
      return "sst";
    case Algorithm::kEST:
      return "est";
    case Algorithm::kPDST:
      return "pdst";
  }
  return "unknown";
}

bool ParseAlgorithm(const std::string& name, Algorithm* algorithm) {
  std::string lower = name;
  std::transform(lower.begin(), lower.end(), lower.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  for (Algorithm a :
       {Algorithm::kRRT, Algorithm::kKPIECE1, Algorithm::kSST, Algorithm::kEST, Algorithm::kPDST}) {
    if (lower == AlgorithmName(a)) {
      *algorithm = a;
      return true;
    }
  }
  return false;
}

const char* TerminationName(Termination termination) {
  switch (termination) {
    case Termination::kSuccess:
      return "success";
    case Termination::kVerificationFailed:
      return "verification_failed";
    case Termination::kTimeLimit:
      return "time_limit";
    case Termination::kDurationExceeded:
      return "duration_exceeded";
    case Termination::kInvalidStart:
      return "invalid_start";
    case Termination::kUnreachableWaypoint:
      return "unreachable_waypoint";
  }
  return "unknown";
}

std::string KinodynamicPlanner::Summary::BriefReport() const {
  std::ostringstream os;
  os.precision(4);
  os << "ompl " << AlgorithmName(algorithm) << " (seed " << seed
     << "): " << TerminationName(termination) << ", duration " << duration << " s, " << legs_solved
     << "/" << legs << " legs, " << tree_states << " tree states in " << solve_time * 1e3 << " ms";
  return os.str();
}

std::string KinodynamicPlanner::Summary::FullReport() const {
  std::ostringstream os;
  os.precision(6);
  os << BriefReport() << "\n"
     << "  message:           " << message << "\n"
     << "  schedule duration: " << duration << " s\n"
     << "  planning time:     " << planning_time << " s (OMPL, all legs)\n";
  for (std::size_t i = 0; i < leg_times.size(); ++i) {
    os << "  leg " << i << ":             solved in " << Seconds(leg_times[i]) << "\n";
  }
  return os.str();
}

namespace {

// One attempt: every leg in order, then the duration bound and verification.
Termination PlanAllLegs(const KinodynamicPlanner::Options& options, const model::Scenario& scenario,
                        detail::PlanningContext& context, const oc::SpaceInformationPtr& si,
                        const Eigen::Vector2d& start_position, Clock::time_point deadline,
                        KinodynamicPlanner::Result* result) {
  auto& summary = result->summary;
  // Start states of the first leg: the pose at rest and the field at E_max in every direction
  // (t = 0 is free: the schedule's first row may hold any field), or the scenario's start field
  // when the schedule continues another.
  std::vector<ob::State*> starts;
  if (scenario.start_field) {
    ob::State* s = si->allocState();
    detail::SetState(s, start_position, model::WrapAngle(scenario.start.heading),
                     *scenario.start_field);
    starts.push_back(s);
  }
  for (unsigned i = 0; i < options.initial_field_directions && !scenario.start_field; ++i) {
    const Eigen::Vector2d toward = scenario.waypoints.front().position - start_position;
    const double a = std::atan2(toward.y(), toward.x()) +
                     2.0 * std::numbers::pi * i / options.initial_field_directions;
    ob::State* s = si->allocState();
    detail::SetState(s, start_position, model::WrapAngle(scenario.start.heading),
                     context.max_field * model::FieldVector(std::cos(a), std::sin(a)));
    starts.push_back(s);
  }
  auto free_states = [&] {
    for (ob::State* s : starts)
      si->freeState(s);
    starts.clear();
  };
  std::optional<detail::ScheduleBuilder> builder;
  for (std::size_t leg = 0; leg < scenario.waypoints.size(); ++leg) {
    context.goal_centre = scenario.waypoints[leg].position;
    context.goal_radius = scenario.waypoints[leg].radius;
    context.goal_heading = scenario.waypoints[leg].heading;
    context.goal_heading_tolerance =
        (1.0 - options.waypoint_margin) * scenario.waypoints[leg].heading_tolerance;
    auto pdef = std::make_shared<ob::ProblemDefinition>(si);
    for (ob::State* s : starts) {
      if (si->isValid(s)) pdef->addStartState(s);
    }
    if (pdef->getStartStateCount() == 0) {
      std::ostringstream os;
      os.precision(4);
      os << (leg == 0 ? "the start" : "leg " + std::to_string(leg) + "'s start")
         << " is closer than the planner's margin (" << model::units::ToMicrometres(context.margin)
         << " um) to an obstacle or a chamber wall";
      summary.message = os.str();
      free_states();
      return Termination::kInvalidStart;
    }
    std::optional<Eigen::Vector2d> next;
    if (leg + 1 < scenario.waypoints.size()) next = scenario.waypoints[leg + 1].position;
    const Eigen::Vector2d from = leg == 0 ? start_position : scenario.waypoints[leg - 1].position;
    const Eigen::Vector2d along = scenario.waypoints[leg].position - from;
    context.goal_arrival =
        scenario.waypoints[leg].heading.value_or(std::atan2(along.y(), along.x()));
    const auto goal = std::make_shared<detail::WaypointGoal>(si, &context, scenario.waypoints[leg],
                                                             options.waypoint_margin, next);
    pdef->setGoal(goal);
    if (options.algorithm == Algorithm::kSST) {
      pdef->setOptimizationObjective(std::make_shared<ob::PathLengthOptimizationObjective>(si));
    }
    const ob::PlannerPtr planner =
        MakePlanner(options, si, pdef, static_cast<std::uint32_t>(context.NextSamplerSeed()));
    planner->setup();

    const auto leg_start = Clock::now();
    auto leg_deadline = deadline;
    if (options.improve_until_time_limit) {
      const double share = std::chrono::duration<double>(deadline - leg_start).count() /
                           static_cast<double>(scenario.waypoints.size() - leg);
      leg_deadline = leg_start + std::chrono::duration_cast<Clock::duration>(
                                     std::chrono::duration<double>(share));
    }
    const bool improve = options.improve_until_time_limit;
    // The planner asks once per iteration: counting the questions is counting the work.
    long iterations = 0;
    const long cap = improve ? 0 : options.max_iterations_per_leg;
    bool out_of_work = false;
    const ob::PlannerTerminationCondition ptc([&] {
      if (!improve && goal->reached()) return true;
      if (cap > 0 && ++iterations > cap) {
        out_of_work = true;
        return true;
      }
      return Clock::now() >= leg_deadline;
    });
    planner->solve(ptc);
    const double leg_time = std::chrono::duration<double>(Clock::now() - leg_start).count();
    summary.planning_time += leg_time;
    ob::PlannerData data(si);
    planner->getPlannerData(data);
    summary.tree_states += static_cast<long>(data.numVertices());
    if (!pdef->hasExactSolution()) {
      summary.message = "no solution for leg " + std::to_string(leg) + " (to waypoint " +
                        std::to_string(leg) + ") within " +
                        (out_of_work ? std::to_string(cap) + " planner iterations"
                                     : "the time limit of " + Seconds(options.time_limit));
      // Between two checked states the cell moves up to v_max h: a disc much smaller than that
      // is hit only by luck.
      if ((1.0 - options.waypoint_margin) * scenario.waypoints[leg].radius <
          0.5 * context.max_speed * options.propagation_step) {
        summary.message += "; its radius is below the planner's resolution (v_max h / 2 = " +
                           std::to_string(model::units::ToMicrometres(0.5 * context.max_speed *
                                                                      options.propagation_step)) +
                           " um): lower propagation_step or enlarge the radius";
      }
      free_states();
      return Termination::kTimeLimit;
    }
    summary.leg_times.push_back(leg_time);
    ++summary.legs_solved;

    const auto& path = *pdef->getSolutionPath()->as<oc::PathControl>();
    if (!builder) builder.emplace(detail::FieldOf(path.getState(0)));
    for (std::size_t i = 0; i < path.getControlCount(); ++i) {
      builder->Apply(detail::TargetOf(path.getControl(i)), path.getControlDuration(i), context.rate,
                     context.rate_control);
    }
    ob::State* end = si->cloneState(path.getState(path.getStateCount() - 1));
    free_states();
    starts.push_back(end);
    if (scenario.max_duration && builder->time() > *scenario.max_duration) break;
  }
  free_states();

  result->schedule = builder->Build();
  summary.duration = result->schedule.Duration();
  if (scenario.max_duration && summary.duration > *scenario.max_duration) {
    summary.message = "the schedule takes at least " + Seconds(summary.duration) +
                      ", longer than max_duration_s = " + Seconds(*scenario.max_duration);
    return Termination::kDurationExceeded;
  }
  result->verification = model::VerifySchedule(scenario, result->schedule);
  if (result->verification.passed) {
    summary.message = "every leg solved; " + result->verification.BriefReport();
    return Termination::kSuccess;
  }
  summary.message = "every leg solved, but " + result->verification.BriefReport();
  return Termination::kVerificationFailed;
}

}  // namespace

KinodynamicPlanner::KinodynamicPlanner() : KinodynamicPlanner(Options{}) {}

KinodynamicPlanner::KinodynamicPlanner(Options options) : options_(std::move(options)) {
  options_.Validate();
}

KinodynamicPlanner::Result KinodynamicPlanner::Plan(const model::Scenario& scenario) const {
  scenario.Validate();
  const auto start_time = Clock::now();
  const auto deadline = start_time + std::chrono::duration_cast<Clock::duration>(
                                         std::chrono::duration<double>(options_.time_limit));
  const detail::OmplMessagesForThisThread messages(options_.verbose);

  Result result;
  Summary& summary = result.summary;
  summary.algorithm = options_.algorithm;
  summary.seed = options_.seed;
  summary.legs = static_cast<int>(scenario.waypoints.size());
  auto finish = [&]() -> Result& {
    summary.solve_time = std::chrono::duration<double>(Clock::now() - start_time).count();
    return result;
  };

  detail::PlanningContext context(scenario, options_);
  if (context.min_field > context.max_field) {
    summary.termination = Termination::kInvalidStart;
    std::ostringstream os;
    os.precision(4);
    os << "no field is valid for the planner: with a ramp step of "
       << model::units::ToVoltsPerCentimetre(context.rate * options_.propagation_step)
       << " V/cm the planner needs |E| >= " << model::units::ToVoltsPerCentimetre(context.min_field)
       << " V/cm (E_min and the chord of one step), above max_V_per_cm = "
       << model::units::ToVoltsPerCentimetre(context.max_field);
    summary.message = os.str();
    return finish();
  }
  // A waypoint whose disc the planner's margins leave no room in cannot be reached by any
  // tree: say so now instead of searching until the time limit.
  for (std::size_t k = 0; k < scenario.waypoints.size(); ++k) {
    const model::Waypoint& w = scenario.waypoints[k];
    const double r = (1.0 - options_.waypoint_margin) * w.radius;
    bool blocked = false;
    if (context.chamber) {
      const Eigen::Vector2d lo(context.chamber->x_min, context.chamber->y_min);
      const Eigen::Vector2d hi(context.chamber->x_max, context.chamber->y_max);
      blocked = (w.position.cwiseMax(lo).cwiseMin(hi) - w.position).norm() > r;
    }
    for (const auto& o : context.obstacles) {
      blocked = blocked || (w.position - o.centre).norm() + r < o.radius;
    }
    if (blocked) {
      std::ostringstream os;
      os.precision(4);
      os << "waypoints[" << k << "] lies within the planner's margin ("
         << model::units::ToMicrometres(context.margin)
         << " um: clearance + v_max h / 2) of a chamber wall or an obstacle; move it, enlarge its "
            "radius, or lower clearance or propagation_step";
      summary.termination = Termination::kUnreachableWaypoint;
      summary.message = os.str();
      return finish();
    }
  }
  const oc::SpaceInformationPtr si = detail::MakeSpaceInformation(&context, options_);

  // Attempts: plan every leg; a schedule longer than max_duration_s (the planners know nothing
  // of it: their first path may wander) or one that fails verification is discarded and the
  // legs are planned again from a new seed stream while time remains. Attempt 0 uses the seed
  // as given; attempt a the stream (seed, a), so results stay reproducible by seed.
  const Eigen::Vector2d start_position(scenario.start.x, scenario.start.y);
  double shortest_discarded = std::numeric_limits<double>::infinity();
  for (int attempt = 0;; ++attempt) {
    context.seed = attempt == 0 ? options_.seed : options_.seed * 0x9e3779b97f4a7c15ULL + attempt;
    context.samplers_made = 0;
    summary.attempts = attempt + 1;
    summary.legs_solved = 0;
    summary.leg_times.clear();
    const Termination t =
        PlanAllLegs(options_, scenario, context, si, start_position, deadline, &result);
    if (t == Termination::kSuccess || t == Termination::kInvalidStart) {
      summary.termination = t;
      return finish();
    }
    if (t == Termination::kTimeLimit) {
      if (std::isfinite(shortest_discarded)) {
        summary.termination = Termination::kDurationExceeded;
        summary.message = "no schedule within max_duration_s = " + Seconds(*scenario.max_duration) +
                          " in " + std::to_string(attempt) + " attempt(s) before the time limit " +
                          "(the shortest took " + Seconds(shortest_discarded) + ")";
      } else {
        summary.termination = Termination::kTimeLimit;
      }
      result.schedule = {};
      return finish();
    }
    if (t == Termination::kDurationExceeded) {
      shortest_discarded = std::min(shortest_discarded, summary.duration);
    }
    summary.termination = t;
    if (Clock::now() >= deadline) {
      if (t == Termination::kDurationExceeded) result.schedule = {};
      return finish();
    }
  }
}

}  // namespace galvaplan::planners
