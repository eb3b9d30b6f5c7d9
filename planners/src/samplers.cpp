#include "samplers.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <vector>

namespace galvaplan::planners::detail {
namespace {

constexpr double kPi = std::numbers::pi;

class CellStateSampler : public ob::StateSampler {
 public:
  CellStateSampler(const ob::StateSpace* space, PlanningContext* context)
      : ob::StateSampler(space), context_(context) {
    rng_.setLocalSeed(context->NextSamplerSeed());
  }

  void sampleUniform(ob::State* state) override {
    if (rng_.uniform01() < kApproachFraction) {
      SampleApproach(state);
      return;
    }
    const Eigen::Vector2d p(rng_.uniformReal(context_->sample_min.x(), context_->sample_max.x()),
                            rng_.uniformReal(context_->sample_min.y(), context_->sample_max.y()));
    SetState(state, p, rng_.uniformReal(-kPi, kPi),
             RandomField(rng_, context_->min_field, context_->max_field));
  }
  // Near `near` within `distance` of the metric: each part spread by its share of it.
  void sampleUniformNear(ob::State* state, const ob::State* near, double distance) override {
    const double dp = distance / kPositionWeight;
    const Eigen::Vector2d p =
        PositionOf(near) + Eigen::Vector2d(rng_.uniformReal(-dp, dp), rng_.uniformReal(-dp, dp));
    const double heading = model::WrapAngle(
        HeadingOf(near) + rng_.uniformReal(-1.0, 1.0) * std::min(kPi, distance / kHeadingWeight));
    SetState(state, p, heading, RandomField(rng_, context_->min_field, context_->max_field));
  }
  void sampleGaussian(ob::State* state, const ob::State* mean, double stddev) override {
    const double sp = stddev / kPositionWeight;
    const Eigen::Vector2d p =
        PositionOf(mean) + Eigen::Vector2d(rng_.gaussian(0.0, sp), rng_.gaussian(0.0, sp));
    const double heading = model::WrapAngle(
        HeadingOf(mean) + rng_.gaussian(0.0, std::min(kPi, stddev / kHeadingWeight)));
    SetState(state, p, heading, RandomField(rng_, context_->min_field, context_->max_field));
  }

 private:
  // A fifth of the uniform samples are approach states of the current waypoint: 1–3 turning
  // radii behind it along an arrival heading (the waypoint's, within its window, or the
  // bearing from the previous waypoint ± 45°), heading toward it. Without them the nearest
  // tree states to the waypoint are often ones passing beside it, inside their own turning
  // circle: they cannot reach it, and RRT keeps choosing them.
  static constexpr double kApproachFraction = 0.2;

  void SampleApproach(ob::State* state) {
    const double spread = context_->goal_heading ? context_->goal_heading_tolerance : 0.25 * kPi;
    const double heading =
        model::WrapAngle(context_->goal_arrival + rng_.uniformReal(-1.0, 1.0) * spread);
    const double back = rng_.uniformReal(1.0, 3.0) * context_->turning_radius;
    const Eigen::Vector2d p =
        context_->goal_centre - back * Eigen::Vector2d(std::cos(heading), std::sin(heading));
    SetState(state, p, heading, RandomField(rng_, context_->min_field, context_->max_field));
  }

  PlanningContext* context_;
};

// Targets on the annulus E_min' ≤ |U| ≤ E_max. sampleNext (KPIECE1) aims a quarter of its
// samples at the current waypoint from the state's position (± 20°): the cell turns toward
// the field, so these steer it home.
class AnnulusControlSampler : public oc::ControlSampler {
 public:
  AnnulusControlSampler(const oc::ControlSpace* space, PlanningContext* context)
      : oc::ControlSampler(space), context_(context) {
    rng_.setLocalSeed(context->NextSamplerSeed());
  }

  void sample(oc::Control* control) override { SetTarget(control, context_->RandomControl(rng_)); }
  void sampleNext(oc::Control* control, const oc::Control* /*previous*/,
                  const ob::State* state) override {
    if (rng_.uniform01() < 0.25) {
      const Eigen::Vector2d d = context_->goal_centre - PositionOf(state);
      const double bearing = std::atan2(d.y(), d.x()) + rng_.uniformReal(-0.35, 0.35);
      SetTarget(control, context_->AimControl(FieldOf(state), bearing));
      return;
    }
    sample(control);
  }

 private:
  PlanningContext* context_;
};

// Steering: tries candidate targets and returns the one, and the number of steps, whose
// propagation comes closest to the sampled state in position (the closest approach along it,
// not its end); dest receives the state reached. Candidates: the field at E_max aimed at the
// sample's position and at bearings ±5°, ±12°, ±25° off it (the cell ends up swimming along the
// field, offset sideways by its turn), then the best aim refined by halving steps from 2.5° to
// 0.31°, and at least one random target. Toward a sample of a waypoint that sets a heading, the
// heading error counts too (in the metric's units).
class SteeringControlSampler : public oc::DirectedControlSampler {
 public:
  SteeringControlSampler(const oc::SpaceInformation* si, PlanningContext* context,
                         unsigned candidates, unsigned max_steps)
      : oc::DirectedControlSampler(si),
        context_(context),
        sampler_(si->getControlSpace().get(), context),
        candidates_(candidates),
        max_steps_(max_steps),
        trial_(si->allocControl()),
        error_(max_steps) {
    path_.resize(max_steps);
    for (auto& s : path_)
      s = si->allocState();
    best_state_ = si->allocState();
  }

  ~SteeringControlSampler() override {
    si_->freeControl(trial_);
    for (auto* s : path_)
      si_->freeState(s);
    si_->freeState(best_state_);
  }

  unsigned int sampleTo(oc::Control* control, const ob::State* source, ob::State* dest) override {
    return sampleTo(control, nullptr, source, dest);
  }

  unsigned int sampleTo(oc::Control* control, const oc::Control* /*previous*/,
                        const ob::State* source, ob::State* dest) override {
    static constexpr double kOffsets[] = {0.0, 5.0, -5.0, 12.0, -12.0, 25.0, -25.0};
    constexpr unsigned kAimed = sizeof(kOffsets) / sizeof(kOffsets[0]);
    const unsigned aimed = candidates_ > 1 ? std::min(kAimed, candidates_ - 1) : 1;
    const Eigen::Vector2d target = PositionOf(dest);
    heading_target_.reset();
    if (context_->goal_heading &&
        (target - context_->goal_centre).norm() <= context_->goal_radius) {
      heading_target_ = HeadingOf(dest);
    }
    const Eigen::Vector2d d = target - PositionOf(source);
    const double bearing = std::atan2(d.y(), d.x());

    double best = std::numeric_limits<double>::infinity();
    unsigned best_steps = 0;
    double best_offset = std::numeric_limits<double>::quiet_NaN();  // of the best aimed try
    for (unsigned c = 0; c < candidates_; ++c) {
      if (c < aimed) {
        SetAim(source, bearing + kOffsets[c] * kDegree);
      } else {
        sampler_.sample(trial_);
      }
      if (Try(source, target, control, &best, &best_steps) && c < aimed) {
        best_offset = kOffsets[c];
      }
    }
    if (!std::isnan(best_offset)) {
      for (double step = 2.5; step > 0.3; step *= 0.5) {
        const double centre = best_offset;
        for (double offset : {centre - step, centre + step}) {
          SetAim(source, bearing + offset * kDegree);
          if (Try(source, target, control, &best, &best_steps)) best_offset = offset;
        }
      }
    }
    if (best_steps > 0) si_->copyState(dest, best_state_);
    return best_steps;
  }

 private:
  static constexpr double kDegree = kPi / 180.0;

  void SetAim(const ob::State* source, double bearing) {
    SetTarget(trial_, context_->AimControl(FieldOf(source), bearing));
  }

  // Propagates trial_ from `source` step by step while valid; if it comes closer to `target`
  // than *best, records the control, the steps and the state, and returns true. A propagation
  // cut short by a wall or an obstacle does not count its last kBackOff steps: a state just
  // short of the wall, heading into it, is a dead end (the cell turns on a ~290 µm radius) that
  // nearest-neighbour queries would keep choosing.
  bool Try(const ob::State* source, const Eigen::Vector2d& target, oc::Control* control,
           double* best, unsigned* best_steps) {
    constexpr unsigned kBackOff = 10;
    unsigned steps = 0;
    bool cut = false;
    for (unsigned k = 0; k < max_steps_; ++k) {
      si_->propagate(k == 0 ? source : path_[k - 1], trial_, 1, path_[k]);
      if (!si_->isValid(path_[k])) {
        cut = true;
        break;
      }
      error_[k] = Error(path_[k], target);
      steps = k + 1;
    }
    const unsigned usable = cut ? (steps > kBackOff ? steps - kBackOff : 0) : steps;
    unsigned found = 0;
    for (unsigned k = 0; k < usable; ++k) {
      if (error_[k] < *best) {
        *best = error_[k];
        found = k + 1;
      }
    }
    if (found == 0) return false;
    *best_steps = found;
    si_->copyControl(control, trial_);
    si_->copyState(best_state_, path_[found - 1]);
    return true;
  }

  double Error(const ob::State* state, const Eigen::Vector2d& target) const {
    double e = (PositionOf(state) - target).squaredNorm();
    if (heading_target_) {
      const double r =
          kHeadingWeight / kPositionWeight * model::WrapAngle(HeadingOf(state) - *heading_target_);
      e += r * r;
    }
    return e;
  }

  PlanningContext* context_;
  AnnulusControlSampler sampler_;
  unsigned candidates_;
  unsigned max_steps_;
  oc::Control* trial_;
  std::vector<ob::State*> path_;
  std::vector<double> error_;
  ob::State* best_state_ = nullptr;
  std::optional<double> heading_target_;
};

}  // namespace

model::FieldVector RandomField(ompl::RNG& rng, double min_field, double max_field) {
  // Half the samples at E_max (where minimum time lives), half uniform in magnitude.
  const double magnitude =
      rng.uniform01() < 0.5 ? max_field : rng.uniformReal(min_field, max_field);
  const double direction = rng.uniformReal(-kPi, kPi);
  return magnitude * model::FieldVector(std::cos(direction), std::sin(direction));
}

ob::StateSamplerPtr MakeStateSampler(const ob::StateSpace* space, PlanningContext* context) {
  return std::make_shared<CellStateSampler>(space, context);
}

oc::ControlSamplerPtr MakeControlSampler(const oc::ControlSpace* space, PlanningContext* context) {
  return std::make_shared<AnnulusControlSampler>(space, context);
}

oc::DirectedControlSamplerPtr MakeSteeringSampler(const oc::SpaceInformation* si,
                                                  PlanningContext* context, unsigned candidates,
                                                  unsigned max_steps) {
  return std::make_shared<SteeringControlSampler>(si, context, candidates, max_steps);
}

}  // namespace galvaplan::planners::detail
