#include "galvaplan/model/route_judge.hpp"

#include "galvaplan/model/obstacle_index.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace galvaplan::model {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

Pose Lerp(const Pose& a, const Pose& b, double s) {
  return {a.x + s * (b.x - a.x), a.y + s * (b.y - a.y), a.heading + s * (b.heading - a.heading)};
}

// Smallest s in [0, 1] with |a + s(b − a) − c| ≤ r, or −1.
double FirstInside(const Pose& a, const Pose& b, const Eigen::Vector2d& c, double r) {
  const double dx = b.x - a.x, dy = b.y - a.y, fx = a.x - c.x(), fy = a.y - c.y();
  const double A = dx * dx + dy * dy, B = 2 * (fx * dx + fy * dy), C = fx * fx + fy * fy - r * r;
  if (C <= 0.0) return 0.0;
  if (A == 0.0) return -1.0;
  const double disc = B * B - 4 * A * C;
  if (disc < 0.0) return -1.0;
  const double s = (-B - std::sqrt(disc)) / (2 * A);
  return s >= 0.0 && s <= 1.0 ? s : -1.0;
}

// Distance from c to the segment a–b and the parameter of the closest point.
double SegmentDistance(const Pose& a, const Pose& b, const Eigen::Vector2d& c, double* at) {
  const double dx = b.x - a.x, dy = b.y - a.y;
  const double len2 = dx * dx + dy * dy;
  double s = len2 > 0.0 ? ((c.x() - a.x) * dx + (c.y() - a.y) * dy) / len2 : 0.0;
  s = std::clamp(s, 0.0, 1.0);
  if (at) *at = s;
  return std::hypot(a.x + s * dx - c.x(), a.y + s * dy - c.y());
}

bool HeadingOk(const Waypoint& w, double heading) {
  if (!w.heading) return true;
  const double d = std::remainder(heading - *w.heading, 2.0 * std::numbers::pi);
  return std::abs(d) <= w.heading_tolerance;
}

}  // namespace

WaypointSequence::WaypointSequence(const std::vector<Waypoint>& waypoints)
    : waypoints_(waypoints), results_(waypoints.size()) {
  Reset();
}

void WaypointSequence::Reset() {
  for (std::size_t k = 0; k < results_.size(); ++k) {
    results_[k] = WaypointResult{};
    results_[k].index = k;
  }
  if (!results_.empty()) {
    results_[0].attempted = true;
    results_[0].closest = kInf;
  }
  next_ = 0;
  has_previous_ = false;
}

void WaypointSequence::Add(double t, const Pose& b) {
  Pose a = has_previous_ ? previous_ : b;
  double ta = has_previous_ ? previous_t_ : t;
  previous_ = b;
  previous_t_ = t;
  has_previous_ = true;
  // The chord a–b may reach several waypoints in turn; each one after the previous.
  while (next_ < results_.size()) {
    const Waypoint& w = waypoints_[next_];
    WaypointResult& r = results_[next_];
    double at = 0.0;
    const double d = SegmentDistance(a, b, w.position, &at);
    if (d < r.closest) {
      r.closest = d;
      r.heading = Lerp(a, b, at).heading;
    }
    r.miss = std::max(0.0, r.closest - w.radius);
    const double s_in = FirstInside(a, b, w.position, w.radius);
    if (s_in < 0.0) break;
    // Inside from s_in on (the chord is short); the first point with the heading in its window.
    double found = -1.0;
    for (int k = 0; k <= 32 && found < 0.0; ++k) {
      const double sk = s_in + (1.0 - s_in) * k / 32.0;
      const Pose p = Lerp(a, b, sk);
      if (std::hypot(p.x - w.position.x(), p.y - w.position.y()) <= w.radius * (1 + 1e-12) &&
          HeadingOk(w, p.heading)) {
        found = sk;
      }
    }
    if (found < 0.0) break;
    const Pose p = Lerp(a, b, found);
    r.reached = true;
    r.time = ta + found * (t - ta);
    r.heading = p.heading;
    r.miss = 0.0;
    r.closest = std::min(r.closest, std::hypot(p.x - w.position.x(), p.y - w.position.y()));
    ++next_;
    if (next_ < results_.size()) {
      results_[next_].attempted = true;
      results_[next_].closest = kInf;
    }
    a = p;  // the rest of the chord
    ta = r.time;
  }
}

PathConstraints::PathConstraints(const std::optional<Chamber>& chamber,
                                 const std::vector<Obstacle>& obstacles)
    : chamber_(chamber), obstacles_(obstacles), contacts_(obstacles.size()) {
  if (obstacles.size() > kIndexedObstacles) index_ = std::make_unique<ObstacleIndex>(obstacles);
}

PathConstraints::~PathConstraints() = default;
PathConstraints::PathConstraints(PathConstraints&&) noexcept = default;

void PathConstraints::CheckObstacle(std::size_t k, double t, const Pose& p) {
  const Obstacle& o = obstacles_[k];
  double at = 0.0;
  const double d = SegmentDistance(previous_, p, o.centre, &at);
  if (d >= o.radius) return;
  ObstacleContact& c = contacts_[k];
  if (!c.touched) {
    const double s_in = std::max(0.0, FirstInside(previous_, p, o.centre, o.radius));
    c.touched = true;
    c.first_time = previous_t_ + s_in * (t - previous_t_);
    touched_any_ = true;
  }
  c.deepest = std::max(c.deepest, o.radius - d);
}

void PathConstraints::Reset() {
  std::fill(contacts_.begin(), contacts_.end(), ObstacleContact{});
  touched_any_ = false;
  chamber_exit_.reset();
  has_previous_ = false;
}

void PathConstraints::Add(double t, const Pose& p) {
  if (chamber_ && !chamber_exit_) {
    const Chamber& c = *chamber_;
    const double out = std::max({c.x_min - p.x, p.x - c.x_max, c.y_min - p.y, p.y - c.y_max});
    if (out > 0.0) chamber_exit_ = ChamberExit{t, out, p};
  }
  if (has_previous_) {
    if (index_) {
      const Eigen::Vector2d a(previous_.x, previous_.y), b(p.x, p.y);
      index_->ForEachInBox(a.cwiseMin(b), a.cwiseMax(b), 0.0,
                           [&](std::size_t k) { CheckObstacle(k, t, p); });
    } else {
      for (std::size_t k = 0; k < obstacles_.size(); ++k)
        CheckObstacle(k, t, p);
    }
  }
  previous_ = p;
  previous_t_ = t;
  has_previous_ = true;
}

}  // namespace galvaplan::model
