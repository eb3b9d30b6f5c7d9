// A collision-free polyline for the initial guess (private).
//
// The default guess goes straight, or round one obstacle by one corner (initial_guess.cpp). When
// neither is clear — a wall of discs, a cluster — a shortest path on a grid over the chamber
// (8-connected, Dijkstra on cell centres; cells within `clearance` of an obstacle's edge or
// outside the chamber are blocked) is pulled taut: from each corner, the next is the farthest
// grid point still in straight sight (every segment at least `clearance` from every obstacle).
#pragma once

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "galvaplan/model/scenario.hpp"

namespace galvaplan::optimal_control::detail {

/// True when the segment a–b stays at least `clearance` from every obstacle's edge and inside
/// the chamber (when there is one; the chamber is convex, so its ends decide).
bool SegmentClear(const model::Scenario& s, const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                  double clearance);

/// Corners of a collision-free polyline from `from` to `to` (both included), or nothing when
/// the grid has no way through. `from` and `to` themselves may lie inside the clearance.
std::optional<std::vector<Eigen::Vector2d>> GridPolyline(const model::Scenario& s,
                                                         const Eigen::Vector2d& from,
                                                         const Eigen::Vector2d& to,
                                                         double clearance);

/// True when no path from `from` to `to` (both outside the discs grown by `margin`) can keep
/// `margin` from every obstacle's edge and stay in the chamber: on a grid over the chamber (or
/// the obstacles' box plus 1 mm and the margin), a cell counts as blocked only if one grown disc
/// covers it entirely, so every free path crosses free cells only and "no way on the grid"
/// proves "no way at all". A way on the grid proves nothing.
bool ProvablySeparated(const model::Scenario& s, const Eigen::Vector2d& from,
                       const Eigen::Vector2d& to, double margin);

}  // namespace galvaplan::optimal_control::detail
