// A spatial index of a scenario's obstacles (an R-tree of their bounding boxes, Boost.Geometry's
// rtree with the R* split, built once by packing), so that a path or a planning window looks
// only at the discs near it: the cost of a query grows with the obstacles it returns, not with
// all the scenario has. Thread-safe to query; allocation-free for ForEach*.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <memory>
#include <type_traits>
#include <vector>

#include "galvaplan/model/scenario.hpp"

namespace galvaplan::model {

class ObstacleIndex {
 public:
  /// Keeps a reference to `obstacles`, which must outlive the index.
  explicit ObstacleIndex(const std::vector<Obstacle>& obstacles);
  ~ObstacleIndex();
  ObstacleIndex(const ObstacleIndex&) = delete;
  ObstacleIndex& operator=(const ObstacleIndex&) = delete;

  /// Calls `visit(i)` for every obstacle i whose disc, grown by `margin` [m], meets the box
  /// [lo, hi] [m] (and for a few whose bounding boxes do: callers test the disc themselves).
  template <typename Visit>
  void ForEachInBox(const Eigen::Vector2d& lo, const Eigen::Vector2d& hi, double margin,
                    Visit&& visit) const {
    Query(lo, hi, margin, &visit, [](void* context, std::size_t i) {
      (*static_cast<std::remove_reference_t<Visit>*>(context))(i);
    });
  }
  /// The indices of the obstacles whose discs grown by `margin` meet the box, increasing.
  [[nodiscard]] std::vector<std::size_t> InBox(const Eigen::Vector2d& lo, const Eigen::Vector2d& hi,
                                               double margin) const;

  [[nodiscard]] std::size_t size() const { return obstacles_.size(); }

 private:
  struct Tree;
  void Query(const Eigen::Vector2d& lo, const Eigen::Vector2d& hi, double margin, void* context,
             void (*visit)(void*, std::size_t)) const;
  const std::vector<Obstacle>& obstacles_;
  std::unique_ptr<Tree> tree_;
};

}  // namespace galvaplan::model
