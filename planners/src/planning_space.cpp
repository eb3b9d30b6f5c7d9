#include "planning_space.hpp"

#include "galvaplan/model/analysis.hpp"

#include "samplers.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/base/spaces/SO2StateSpace.h>
#include <ompl/control/spaces/RealVectorControlSpace.h>

namespace galvaplan::planners::detail {
namespace {

constexpr double kPi = std::numbers::pi;
using RealState = ob::RealVectorStateSpace::StateType;
using AngleState = ob::SO2StateSpace::StateType;
using RealControl = oc::RealVectorControlSpace::ControlType;

// The fastest the cell swims at any |E| ≤ E_max [m/s]: the off-axis maximum of Eq. 6
// (~1650 µm/s at 5 V/cm), from a grid of relative angles and magnitudes, 2 % added for the grid.
double MaxSpeed(const model::OverdampedDynamics& dynamics, double max_field) {
  double best = dynamics.forces().RegularPropulsion();
  for (int m = 1; m <= 20; ++m) {
    const double e = max_field * m / 20.0;
    for (int i = 0; i < 1440; ++i) {
      best = std::max(best, dynamics.forces().Propulsion(-kPi + 2.0 * kPi * i / 1440.0, e));
    }
  }
  return 1.02 * best / dynamics.translational_drag();
}

// SplitMix64: a well-mixed 32-bit seed from a 64-bit counter.
std::uint32_t MixSeed(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  x ^= x >> 31;
  return static_cast<std::uint32_t>(x) | 1u;  // OMPL treats a seed of 0 as "unset"
}

// The planning state space. Its distance from a (a tree state) to b (a sample) is how far the
// cell has to swim from a to b's position, turning on the minimum turning radius and then going
// straight (reachability: a point beside the cell, inside its turning circle, is far), plus the
// heading mismatch at arrival and the field difference, weighted as the header says. It is not
// symmetric, so the planners that query it use exact (linear) nearest neighbours.
class CellStateSpace : public ob::CompoundStateSpace {
 public:
  explicit CellStateSpace(double turning_radius) : turning_radius_(turning_radius) {
    setName("CellState");
    addSubspace(std::make_shared<ob::RealVectorStateSpace>(2), kPositionWeight);
    addSubspace(std::make_shared<ob::SO2StateSpace>(), kHeadingWeight);
    addSubspace(std::make_shared<ob::RealVectorStateSpace>(2), kFieldWeight);
    lock();
  }
  bool isMetricSpace() const override { return false; }
  double distance(const ob::State* a, const ob::State* b) const override {
    const Eigen::Vector2d d = PositionOf(b) - PositionOf(a);
    const double h = HeadingOf(a);
    const double c = std::cos(h), s = std::sin(h);
    const double x = c * d.x() + s * d.y(), y = -s * d.x() + c * d.y();
    double left_arrival = 0.0, right_arrival = 0.0;
    const double left = model::TurnThenStraight(x, y, turning_radius_, &left_arrival);
    const double right = model::TurnThenStraight(x, -y, turning_radius_, &right_arrival);
    const double length = std::min(left, right);
    const double arrival = h + (left <= right ? left_arrival : -right_arrival);
    return kPositionWeight * length +
           kHeadingWeight * std::abs(model::WrapAngle(arrival - HeadingOf(b))) +
           kFieldWeight * (FieldOf(a) - FieldOf(b)).norm();
  }

 private:
  double turning_radius_;
};

// The ramp toward the control's target, integrated by the model's stepper in substeps that end
// where the ramp ends (the field is linear inside every substep).
class RampPropagator : public oc::StatePropagator {
 public:
  RampPropagator(const oc::SpaceInformationPtr& si, PlanningContext* context)
      : oc::StatePropagator(si), context_(context) {}

  void propagate(const ob::State* state, const oc::Control* control, double duration,
                 ob::State* result) const override {
    const FieldRamp ramp{FieldOf(state), TargetOf(control), context_->rate, context_->rate_control};
    const Eigen::Vector2d p = PositionOf(state);
    model::OverdampedDynamics::State x(p.x(), p.y(), HeadingOf(state));
    const double tr = ramp.Duration();
    double t = 0.0;
    model::FieldVector e = std::isfinite(context_->rate) ? ramp.start : ramp.target;
    while (t < duration) {
      double t_next = std::min(duration, t + context_->step);
      if (t < tr && tr < t_next) t_next = tr;
      const model::FieldVector e_next = ramp.At(t_next);
      x = context_->stepper.Step(x, e, e_next, t_next - t);
      e = e_next;
      t = t_next;
    }
    SetState(result, {x[0], x[1]}, model::WrapAngle(x[2]), ramp.At(duration));
  }

  bool canPropagateBackward() const override { return false; }

 private:
  PlanningContext* context_;
};

class CellValidityChecker : public ob::StateValidityChecker {
 public:
  CellValidityChecker(const oc::SpaceInformationPtr& si, const PlanningContext* context)
      : ob::StateValidityChecker(si.get()), context_(context) {}

  bool isValid(const ob::State* state) const override {
    const Eigen::Vector2d p = PositionOf(state);
    const model::FieldVector e = FieldOf(state);
    if (!p.allFinite() || !e.allFinite() || !std::isfinite(HeadingOf(state))) return false;
    if (context_->chamber && !context_->chamber->Contains(p)) return false;
    for (const auto& o : context_->obstacles) {
      if ((p - o.centre).squaredNorm() < o.radius * o.radius) return false;
    }
    const double magnitude = e.norm();
    return magnitude >= context_->min_field && magnitude <= context_->max_field * (1.0 + 1e-12);
  }

 private:
  const PlanningContext* context_;
};

// KPIECE1, EST and PDST discretize this projection: the centre's position, 50 µm cells.
class PositionProjection : public ob::ProjectionEvaluator {
 public:
  explicit PositionProjection(const ob::StateSpace* space) : ob::ProjectionEvaluator(space) {}
  unsigned int getDimension() const override { return 2; }
  void defaultCellSizes() override { cellSizes_ = {50e-6, 50e-6}; }
  void project(const ob::State* state, Eigen::Ref<Eigen::VectorXd> projection) const override {
    const Eigen::Vector2d p = PositionOf(state);
    projection(0) = p.x();
    projection(1) = p.y();
  }
};

}  // namespace

PlanningContext::PlanningContext(const model::Scenario& scenario,
                                 const KinodynamicPlanner::Options& options)
    : stepper(model::OverdampedDynamics(scenario.cell)),
      step(options.propagation_step),
      seed(options.seed) {
  rate_control = options.control == KinodynamicPlanner::Options::ControlMode::kFieldRate &&
                 scenario.field.max_rate.has_value();
  // The ramp runs a hair below the limit so that rounding never lifts |ΔE|/Δt above it.
  rate = scenario.field.max_rate ? *scenario.field.max_rate * (1.0 - 1e-6)
                                 : std::numeric_limits<double>::infinity();
  max_field = scenario.field.max_magnitude;
  const double chord = std::isfinite(rate) ? rate * step : 0.0;
  min_field = std::sqrt(scenario.field.min_magnitude * scenario.field.min_magnitude +
                        0.25 * chord * chord) *
              (1.0 + 1e-9);
  max_speed = MaxSpeed(stepper.dynamics(), max_field);
  turning_radius = model::TightestLeftTurn(scenario.cell, max_field).radius;
  margin = options.clearance + 0.5 * max_speed * step;
  if (scenario.chamber) {
    model::Chamber c = *scenario.chamber;
    c.x_min += margin;
    c.x_max -= margin;
    c.y_min += margin;
    c.y_max -= margin;
    chamber = c;
  }
  for (auto o : scenario.obstacles) {
    o.radius += margin;
    obstacles.push_back(o);
  }
  // Uniform samples: the chamber, or the box around the start, the waypoints and the obstacles
  // grown by 1 mm (room for the loops a turn needs: the turning radius is ~290 µm).
  if (chamber) {
    sample_min = {chamber->x_min, chamber->y_min};
    sample_max = {chamber->x_max, chamber->y_max};
  } else {
    sample_min = sample_max = Eigen::Vector2d(scenario.start.x, scenario.start.y);
    for (const auto& w : scenario.waypoints) {
      sample_min = sample_min.cwiseMin(w.position);
      sample_max = sample_max.cwiseMax(w.position);
    }
    for (const auto& o : scenario.obstacles) {
      sample_min = sample_min.cwiseMin(o.centre - Eigen::Vector2d::Constant(o.radius));
      sample_max = sample_max.cwiseMax(o.centre + Eigen::Vector2d::Constant(o.radius));
    }
    sample_min -= Eigen::Vector2d::Constant(1e-3);
    sample_max += Eigen::Vector2d::Constant(1e-3);
  }
}

model::FieldVector PlanningContext::AimControl(const model::FieldVector& now,
                                               double bearing) const {
  const model::FieldVector aim =
      max_field * model::FieldVector(std::cos(bearing), std::sin(bearing));
  if (!rate_control) return aim;
  const model::FieldVector d = aim - now;
  const double n = d.norm();
  return n > 0.0 ? model::FieldVector(rate * d / n) : model::FieldVector::Zero();
}

model::FieldVector PlanningContext::RandomControl(ompl::RNG& rng) const {
  if (!rate_control) return RandomField(rng, min_field, max_field);
  const double magnitude = rng.uniform01() < 0.5 ? rate : rng.uniformReal(0.0, rate);
  const double direction = rng.uniformReal(-kPi, kPi);
  return magnitude * model::FieldVector(std::cos(direction), std::sin(direction));
}

std::uint32_t PlanningContext::NextSamplerSeed() {
  return MixSeed(seed * 0x100000001b3ULL + (++samplers_made));
}

Eigen::Vector2d PositionOf(const ob::State* state) {
  const auto* v = state->as<ob::CompoundState>()->as<RealState>(0)->values;
  return {v[0], v[1]};
}
double HeadingOf(const ob::State* state) {
  return state->as<ob::CompoundState>()->as<AngleState>(1)->value;
}
model::FieldVector FieldOf(const ob::State* state) {
  const auto* v = state->as<ob::CompoundState>()->as<RealState>(2)->values;
  return {v[0], v[1]};
}
void SetState(ob::State* state, const Eigen::Vector2d& position, double heading,
              const model::FieldVector& field) {
  auto* c = state->as<ob::CompoundState>();
  c->as<RealState>(0)->values[0] = position.x();
  c->as<RealState>(0)->values[1] = position.y();
  c->as<AngleState>(1)->value = heading;
  c->as<RealState>(2)->values[0] = field.x();
  c->as<RealState>(2)->values[1] = field.y();
}
model::FieldVector TargetOf(const oc::Control* control) {
  const auto* v = control->as<RealControl>()->values;
  return {v[0], v[1]};
}
void SetTarget(oc::Control* control, const model::FieldVector& target) {
  auto* v = control->as<RealControl>()->values;
  v[0] = target.x();
  v[1] = target.y();
}

ob::StateSpacePtr MakeStateSpace(PlanningContext* context) {
  auto space = std::make_shared<CellStateSpace>(context->turning_radius);
  ob::RealVectorBounds pb(2);
  pb.setLow(0, context->sample_min.x());
  pb.setHigh(0, context->sample_max.x());
  pb.setLow(1, context->sample_min.y());
  pb.setHigh(1, context->sample_max.y());
  space->as<ob::RealVectorStateSpace>(0)->setBounds(pb);
  space->as<ob::RealVectorStateSpace>(2)->setBounds(-context->max_field, context->max_field);
  space->setStateSamplerAllocator(
      [context](const ob::StateSpace* s) { return MakeStateSampler(s, context); });
  space->registerDefaultProjection(std::make_shared<PositionProjection>(space.get()));
  return space;
}

oc::ControlSpacePtr MakeControlSpace(const ob::StateSpacePtr& space, PlanningContext* context) {
  auto controls = std::make_shared<oc::RealVectorControlSpace>(space, 2);
  ob::RealVectorBounds b(2);
  b.setLow(-context->max_field);
  b.setHigh(context->max_field);
  controls->setBounds(b);
  controls->setControlSamplerAllocator(
      [context](const oc::ControlSpace* cs) -> oc::ControlSamplerPtr {
        return MakeControlSampler(cs, context);
      });
  return controls;
}

oc::SpaceInformationPtr MakeSpaceInformation(PlanningContext* context,
                                             const KinodynamicPlanner::Options& options) {
  const ob::StateSpacePtr space = MakeStateSpace(context);
  auto si = std::make_shared<oc::SpaceInformation>(space, MakeControlSpace(space, context));
  si->setStatePropagator(std::make_shared<RampPropagator>(si, context));
  si->setStateValidityChecker(std::make_shared<CellValidityChecker>(si, context));
  si->setPropagationStepSize(options.propagation_step);
  si->setMinMaxControlDuration(options.min_control_steps, options.max_control_steps);
  const unsigned candidates = options.steering_candidates;
  const unsigned max_steps = options.max_control_steps;
  si->setDirectedControlSamplerAllocator(
      [context, candidates,
       max_steps](const oc::SpaceInformation* s) -> oc::DirectedControlSamplerPtr {
        return MakeSteeringSampler(s, context, candidates, max_steps);
      });
  si->setup();
  return si;
}

WaypointGoal::WaypointGoal(const oc::SpaceInformationPtr& si, PlanningContext* context,
                           const model::Waypoint& waypoint, double margin,
                           std::optional<Eigen::Vector2d> next)
    : ob::GoalSampleableRegion(si),
      context_(context),
      centre_(waypoint.position),
      radius_((1.0 - margin) * waypoint.radius),
      heading_(waypoint.heading),
      heading_tolerance_((1.0 - margin) * waypoint.heading_tolerance),
      next_(next),
      si_control_(si.get()),
      probe_control_(si->allocControl()),
      probe_a_(si->allocState()),
      probe_b_(si->allocState()) {
  rng_.setLocalSeed(context->NextSamplerSeed());
}

double WaypointGoal::distanceGoal(const ob::State* state) const {
  double d = kPositionWeight * std::max(0.0, (PositionOf(state) - centre_).norm() - radius_);
  if (heading_) {
    const double off = std::abs(model::WrapAngle(HeadingOf(state) - *heading_));
    d += kHeadingWeight * std::max(0.0, off - heading_tolerance_);
  }
  return d;
}

WaypointGoal::~WaypointGoal() {
  si_control_->freeControl(probe_control_);
  si_control_->freeState(probe_a_);
  si_control_->freeState(probe_b_);
}

bool WaypointGoal::Viable(const ob::State* state) const {
  if (!next_) return true;
  const Eigen::Vector2d d = *next_ - PositionOf(state);
  const double bearing = std::atan2(d.y(), d.x());
  SetTarget(probe_control_, context_->AimControl(FieldOf(state), bearing));
  si_control_->copyState(probe_a_, state);
  for (unsigned k = 0; k < kViabilitySteps; ++k) {
    si_control_->propagate(probe_a_, probe_control_, 1, probe_b_);
    if (!si_control_->isValid(probe_b_)) return false;
    if ((PositionOf(probe_b_) - *next_).norm() < radius_) return true;
    std::swap(probe_a_, probe_b_);
  }
  return true;
}

bool WaypointGoal::isSatisfied(const ob::State* state) const {
  return isSatisfied(state, nullptr);
}

bool WaypointGoal::isSatisfied(const ob::State* state, double* distance) const {
  const double d = distanceGoal(state);
  if (distance) *distance = d;
  const bool satisfied = d <= 0.0 && Viable(state);
  reached_ = reached_ || satisfied;
  return satisfied;
}

void WaypointGoal::sampleGoal(ob::State* state) const {
  // Inside half the disc (a state that comes close to the sample then lands inside it).
  const double r = 0.5 * radius_ * std::sqrt(rng_.uniform01());
  const double a = rng_.uniformReal(-kPi, kPi);
  const Eigen::Vector2d p = centre_ + r * Eigen::Vector2d(std::cos(a), std::sin(a));
  const double heading =
      heading_ ? model::WrapAngle(*heading_ + rng_.uniformReal(-1.0, 1.0) * heading_tolerance_)
               : model::WrapAngle(context_->goal_arrival + rng_.uniformReal(-0.25, 0.25) * kPi);
  SetState(state, p, heading, RandomField(rng_, context_->min_field, context_->max_field));
}

unsigned int WaypointGoal::maxSampleCount() const {
  return std::numeric_limits<unsigned int>::max();
}

}  // namespace galvaplan::planners::detail
