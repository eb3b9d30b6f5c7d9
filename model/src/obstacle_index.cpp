#include "galvaplan/model/obstacle_index.hpp"

#include <algorithm>
#include <boost/geometry.hpp>
#include <boost/geometry/index/rtree.hpp>
#include <boost/iterator/function_output_iterator.hpp>
#include <utility>

namespace galvaplan::model {

namespace bg = boost::geometry;
namespace bgi = boost::geometry::index;

using Point = bg::model::point<double, 2, bg::cs::cartesian>;
using Box = bg::model::box<Point>;
using Value = std::pair<Box, std::size_t>;

struct ObstacleIndex::Tree {
  bgi::rtree<Value, bgi::rstar<16>> rtree;
};

ObstacleIndex::ObstacleIndex(const std::vector<Obstacle>& obstacles)
    : obstacles_(obstacles), tree_(std::make_unique<Tree>()) {
  std::vector<Value> values;
  values.reserve(obstacles.size());
  for (std::size_t i = 0; i < obstacles.size(); ++i) {
    const Obstacle& o = obstacles[i];
    values.emplace_back(Box(Point(o.centre.x() - o.radius, o.centre.y() - o.radius),
                            Point(o.centre.x() + o.radius, o.centre.y() + o.radius)),
                        i);
  }
  tree_->rtree = bgi::rtree<Value, bgi::rstar<16>>(values.begin(), values.end());  // packing
}

ObstacleIndex::~ObstacleIndex() = default;

void ObstacleIndex::Query(const Eigen::Vector2d& lo, const Eigen::Vector2d& hi, double margin,
                          void* context, void (*visit)(void*, std::size_t)) const {
  const Box query(Point(lo.x() - margin, lo.y() - margin), Point(hi.x() + margin, hi.y() + margin));
  // The visitor form of the query recurses on the call stack: no allocation (the iterator form
  // keeps its own stack on the heap).
  tree_->rtree.query(
      bgi::intersects(query),
      boost::make_function_output_iterator([&](const Value& v) { visit(context, v.second); }));
}

std::vector<std::size_t> ObstacleIndex::InBox(const Eigen::Vector2d& lo, const Eigen::Vector2d& hi,
                                              double margin) const {
  std::vector<std::size_t> out;
  ForEachInBox(lo, hi, margin, [&](std::size_t i) {
    // The disc grown by the margin against the box: the distance from the centre to the box.
    const Obstacle& o = obstacles_[i];
    const Eigen::Vector2d c = o.centre.cwiseMax(lo).cwiseMin(hi);
    if ((c - o.centre).norm() <= o.radius + margin) out.push_back(i);
  });
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace galvaplan::model
