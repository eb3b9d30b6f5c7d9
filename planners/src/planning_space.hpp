// The OMPL side of the kinodynamic planner (private to planners/): the state and control
// spaces, the propagator, validity, goals, samplers and the X–Y projection. The maths is in
// kinodynamic_planner.hpp; units are SI, and the state space's subspace weights make its metric
// read in millimetre-equivalents (docs/planning.md).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include <ompl/base/ProjectionEvaluator.h>
#include <ompl/base/StateSampler.h>
#include <ompl/base/StateValidityChecker.h>
#include <ompl/base/goals/GoalSampleableRegion.h>
#include <ompl/control/ControlSampler.h>
#include <ompl/control/DirectedControlSampler.h>
#include <ompl/control/SpaceInformation.h>
#include <ompl/control/StatePropagator.h>
#include <ompl/util/RandomNumbers.h>

#include "field_ramp.hpp"
#include "galvaplan/model/integrators.hpp"
#include "galvaplan/model/scenario.hpp"
#include "galvaplan/planners/kinodynamic_planner.hpp"

namespace galvaplan::planners::detail {

namespace ob = ompl::base;
namespace oc = ompl::control;

/// Subspace weights of the metric: 1 per mm of position, 0.29 per rad of heading (a radian
/// counts like the cell's minimum turning radius, ~290 µm: turning round costs about what
/// swimming π × 290 µm does), 2e-5 per V/m of field (5 V/cm counts like 10 µm).
constexpr double kPositionWeight = 1e3;
constexpr double kHeadingWeight = 0.29;
constexpr double kFieldWeight = 2e-5;

/// Everything the callbacks of one plan share. Built once per plan from the scenario.
struct PlanningContext {
  PlanningContext(const model::Scenario& scenario, const KinodynamicPlanner::Options& options);

  model::OverdampedStepper stepper;
  double step = 0.01;         ///< propagation step h [s]
  double rate = 0.0;          ///< ρ [V/m/s]; ∞ = unlimited
  bool rate_control = false;  ///< controls are rates dE/dt (ControlMode::kFieldRate)
  double max_field = 0.0;     ///< E_max [V/m]
  double min_field = 0.0;     ///< E_min' [V/m] (see header)
  double max_speed = 0.0;     ///< v_max at E_max [m/s]
  /// The smallest v / |φ̇| over relative angles at E_max [m]: 290 µm for Table 1, at 98° off
  /// the field, and the same at any |E| (the speed and the turn rate scale alike).
  double turning_radius = 0.0;
  double margin = 0.0;                                    ///< m = clearance + v_max h / 2 [m]
  std::optional<model::Chamber> chamber;                  ///< shrunk by m
  std::vector<model::Obstacle> obstacles;                 ///< grown by m
  Eigen::Vector2d sample_min, sample_max;                 ///< box of uniform position samples
  Eigen::Vector2d goal_centre = Eigen::Vector2d::Zero();  ///< the current leg's waypoint
  double goal_radius = 0.0;                               ///< its radius [m]
  std::optional<double> goal_heading;                     ///< its heading, when it sets one
  double goal_heading_tolerance = 0.0;                    ///< its window, shrunk [rad]
  double goal_arrival = 0.0;  ///< its heading, or the bearing from the previous waypoint [rad]
  std::uint64_t seed = 1;
  std::uint64_t samplers_made = 0;  ///< samplers allocated so far: each gets its own seed

  /// The control that steers the field from `now` toward E_max along `bearing` [rad]: that
  /// field itself (a target field), or the rate ρ toward it (a rate control).
  [[nodiscard]] model::FieldVector AimControl(const model::FieldVector& now, double bearing) const;
  /// A random control: a target on the annulus E_min' ≤ |U| ≤ E_max, or a rate |U| ≤ ρ.
  [[nodiscard]] model::FieldVector RandomControl(ompl::RNG& rng) const;

  /// A fresh seed for the next sampler, from (seed, samplers_made): deterministic by order.
  std::uint32_t NextSamplerSeed();
};

/// Accessors of a planning state (compound: position R², heading SO(2), field R²).
Eigen::Vector2d PositionOf(const ob::State* state);
double HeadingOf(const ob::State* state);
model::FieldVector FieldOf(const ob::State* state);
void SetState(ob::State* state, const Eigen::Vector2d& position, double heading,
              const model::FieldVector& field);
model::FieldVector TargetOf(const oc::Control* control);
void SetTarget(oc::Control* control, const model::FieldVector& target);

/// The state space (with its sampler and X–Y projection registered) and the control space.
ob::StateSpacePtr MakeStateSpace(PlanningContext* context);
oc::ControlSpacePtr MakeControlSpace(const ob::StateSpacePtr& space, PlanningContext* context);

/// The space information: propagator, validity, step, control durations, steering sampler.
oc::SpaceInformationPtr MakeSpaceInformation(PlanningContext* context,
                                             const KinodynamicPlanner::Options& options);

/// Waypoint k's disc (shrunk) and heading window (shrunk), sampleable.
class WaypointGoal : public ob::GoalSampleableRegion {
 public:
  /// Goal samples get the waypoint's heading (within its window) or, when it sets none,
  /// context->goal_arrival (the bearing from the previous waypoint) ± 45°.
  /// `next` (when there is a next waypoint): a state in the disc satisfies the goal only if it
  /// is not a dead end: steered at `next` (the field at E_max aimed at it), it stays valid for
  /// kViabilitySteps propagation steps or reaches `next`. Leg-by-leg planning would otherwise
  /// end legs heading into a wall, where the next leg cannot start.
  WaypointGoal(const oc::SpaceInformationPtr& si, PlanningContext* context,
               const model::Waypoint& waypoint, double margin, std::optional<Eigen::Vector2d> next);
  ~WaypointGoal() override;
  static constexpr unsigned kViabilitySteps = 50;
  /// Some state has satisfied the goal (a planner that does not stop at its first solution,
  /// SST, is stopped through this).
  [[nodiscard]] bool reached() const { return reached_; }
  /// 0 inside the (shrunk) disc and window; outside, the metric's distance to them.
  double distanceGoal(const ob::State* state) const override;
  /// distanceGoal(state) == 0 (OMPL's GoalRegion asks for < threshold, which 0 never meets).
  bool isSatisfied(const ob::State* state) const override;
  bool isSatisfied(const ob::State* state, double* distance) const override;
  void sampleGoal(ob::State* state) const override;
  unsigned int maxSampleCount() const override;

 private:
  PlanningContext* context_;
  Eigen::Vector2d centre_;
  double radius_;
  std::optional<double> heading_;
  double heading_tolerance_;
  std::optional<Eigen::Vector2d> next_;
  oc::SpaceInformation* si_control_;
  oc::Control* probe_control_;
  mutable ob::State* probe_a_;
  mutable ob::State* probe_b_;
  mutable ompl::RNG rng_;
  mutable bool reached_ = false;

  bool Viable(const ob::State* state) const;
};

}  // namespace galvaplan::planners::detail
