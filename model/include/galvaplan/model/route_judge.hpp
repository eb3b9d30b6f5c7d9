// The rules a path is judged by, applied sample by sample: the waypoints in order, and the
// chamber and the obstacles. Verification (verification.hpp) runs them over a simulated path;
// the closed-loop plant (plant.hpp) runs them while the cell swims, to stop it when it has
// succeeded or failed.
//
// A path is a sequence of samples (t_i, pose_i), joined by chords.
//
//  - WaypointSequence: waypoint k is reached at the first time after waypoint k−1 was reached
//    at which the centre is within its radius (and the judged heading within its window, when
//    the waypoint has one). Each chord is searched for the first point inside the disc (a
//    quadratic in the chord's parameter); from there 33 points of the rest of the chord are
//    tried for the heading window, the heading interpolated linearly. One chord may reach
//    several waypoints in turn. Also kept per waypoint: the closest approach of the centre while
//    it was the next one to reach (segment–point distance), and the heading there.
//  - PathConstraints: the chamber is checked at every sample (a convex box contains a chord whose
//    ends it contains); every obstacle against every chord (segment–disc distance), with the
//    time of first entry and the deepest penetration. Beyond kIndexedObstacles obstacles, each
//    chord asks an ObstacleIndex (obstacle_index.hpp) for the discs near it.
//
// Neither allocates after construction (the per-waypoint and per-obstacle records are sized
// then); Reset() starts a new path.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <memory>
#include <optional>
#include <vector>

#include "galvaplan/model/scenario.hpp"
#include "galvaplan/model/simulation.hpp"

namespace galvaplan::model {

struct WaypointResult {
  std::size_t index = 0;
  bool reached = false;
  double time = 0.0;     ///< when reached [s]
  double closest = 0.0;  ///< closest approach of the centre while it was the next waypoint [m]
  double miss = 0.0;     ///< max(0, closest − radius) [m]; 0 when reached
  double heading = 0.0;  ///< heading when reached (or at the closest approach) [rad]
  /// False for a waypoint after the first one missed: it was never the next one to reach, so
  /// `closest` and `miss` say nothing about it.
  bool attempted = false;
};

class WaypointSequence {
 public:
  /// Keeps a reference to `waypoints`, which must outlive this object.
  explicit WaypointSequence(const std::vector<Waypoint>& waypoints);

  /// Starts a new path: no sample, no waypoint reached.
  void Reset();
  /// The next sample of the path; `pose.heading` is the heading the windows are judged on.
  void Add(double t, const Pose& pose);

  /// Every waypoint reached.
  [[nodiscard]] bool Complete() const { return next_ == results_.size(); }
  /// Index of the next waypoint to reach (== size when complete).
  [[nodiscard]] std::size_t next() const { return next_; }
  /// Per-waypoint results so far: `miss` is final for reached waypoints; for the next one it is
  /// its miss up to now (closest − radius), and later ones are not attempted.
  [[nodiscard]] const std::vector<WaypointResult>& results() const { return results_; }

 private:
  const std::vector<Waypoint>& waypoints_;
  std::vector<WaypointResult> results_;
  std::size_t next_ = 0;
  bool has_previous_ = false;
  double previous_t_ = 0.0;
  Pose previous_;
};

class ObstacleIndex;

class PathConstraints {
 public:
  /// Above this many obstacles the chords are checked through a spatial index.
  static constexpr std::size_t kIndexedObstacles = 32;

  struct ObstacleContact {
    bool touched = false;
    double first_time = 0.0;  ///< first entry [s]
    double deepest = 0.0;     ///< deepest penetration so far [m]
  };
  struct ChamberExit {
    double time = 0.0;      ///< first sample outside [s]
    double distance = 0.0;  ///< how far outside it is [m]
    Pose pose;
  };

  /// Keeps references to `chamber` and `obstacles`, which must outlive this object.
  PathConstraints(const std::optional<Chamber>& chamber, const std::vector<Obstacle>& obstacles);
  ~PathConstraints();
  PathConstraints(PathConstraints&&) noexcept;

  void Reset();
  /// The next sample of the path.
  void Add(double t, const Pose& pose);

  /// Some obstacle touched, or the chamber left.
  [[nodiscard]] bool Violated() const { return touched_any_ || chamber_exit_.has_value(); }
  [[nodiscard]] bool TouchedObstacle() const { return touched_any_; }
  [[nodiscard]] const std::optional<ChamberExit>& chamber_exit() const { return chamber_exit_; }
  [[nodiscard]] const std::vector<ObstacleContact>& contacts() const { return contacts_; }

 private:
  void CheckObstacle(std::size_t k, double t, const Pose& p);

  const std::optional<Chamber>& chamber_;
  const std::vector<Obstacle>& obstacles_;
  std::unique_ptr<ObstacleIndex> index_;  // when there are many obstacles
  std::vector<ObstacleContact> contacts_;
  bool touched_any_ = false;
  std::optional<ChamberExit> chamber_exit_;
  bool has_previous_ = false;
  double previous_t_ = 0.0;
  Pose previous_;
};

}  // namespace galvaplan::model
