#include "guess_path.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <queue>
#include <utility>

namespace galvaplan::optimal_control::detail {
namespace {

// Cells along the longer side of the grid: 4 mm / 200 = 20 µm, finer than any clearance that
// matters here and ≲ 1 ms of search.
constexpr int kCellsAlongLongerSide = 200;

double SegmentDistance(const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                       const Eigen::Vector2d& p) {
  const Eigen::Vector2d d = b - a;
  const double len2 = d.squaredNorm();
  const double s = len2 > 0.0 ? std::clamp((p - a).dot(d) / len2, 0.0, 1.0) : 0.0;
  return (a + s * d - p).norm();
}

}  // namespace

bool SegmentClear(const model::Scenario& s, const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                  double clearance) {
  if (s.chamber && !(s.chamber->Contains(a) && s.chamber->Contains(b))) return false;
  for (const model::Obstacle& o : s.obstacles) {
    if (SegmentDistance(a, b, o.centre) < o.radius + clearance) return false;
  }
  return true;
}

std::optional<std::vector<Eigen::Vector2d>> GridPolyline(const model::Scenario& s,
                                                         const Eigen::Vector2d& from,
                                                         const Eigen::Vector2d& to,
                                                         double clearance) {
  // The grid: the chamber, or without one the box round the ends and the obstacles plus 1 mm.
  Eigen::Vector2d lo = from.cwiseMin(to), hi = from.cwiseMax(to);
  if (s.chamber) {
    lo = {s.chamber->x_min, s.chamber->y_min};
    hi = {s.chamber->x_max, s.chamber->y_max};
  } else {
    for (const model::Obstacle& o : s.obstacles) {
      lo = lo.cwiseMin(o.centre - Eigen::Vector2d::Constant(o.radius));
      hi = hi.cwiseMax(o.centre + Eigen::Vector2d::Constant(o.radius));
    }
    lo -= Eigen::Vector2d::Constant(1e-3);
    hi += Eigen::Vector2d::Constant(1e-3);
  }
  const Eigen::Vector2d extent = hi - lo;
  const double cell = extent.maxCoeff() / kCellsAlongLongerSide;
  if (!(cell > 0.0) || !std::isfinite(cell)) return std::nullopt;
  const int nx = std::max(2, static_cast<int>(std::ceil(extent.x() / cell)) + 1);
  const int ny = std::max(2, static_cast<int>(std::ceil(extent.y() / cell)) + 1);
  auto centre = [&](int i, int j) { return Eigen::Vector2d(lo.x() + i * cell, lo.y() + j * cell); };
  auto nearest = [&](const Eigen::Vector2d& p) {
    const int i = std::clamp(static_cast<int>(std::lround((p.x() - lo.x()) / cell)), 0, nx - 1);
    const int j = std::clamp(static_cast<int>(std::lround((p.y() - lo.y()) / cell)), 0, ny - 1);
    return j * nx + i;
  };
  std::vector<char> blocked(static_cast<std::size_t>(nx) * ny, 0);
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      const Eigen::Vector2d p = centre(i, j);
      bool b = s.chamber && !s.chamber->Contains(p);
      for (const model::Obstacle& o : s.obstacles) {
        b = b || (p - o.centre).norm() < o.radius + clearance;
      }
      blocked[static_cast<std::size_t>(j * nx + i)] = b;
    }
  }
  const int source = nearest(from), target = nearest(to);
  if (source == target) return std::vector<Eigen::Vector2d>{from, to};
  blocked[static_cast<std::size_t>(source)] = blocked[static_cast<std::size_t>(target)] = 0;

  // Dijkstra, 8-connected; ties broken by cell index, so the path is deterministic.
  std::vector<double> dist(blocked.size(), std::numeric_limits<double>::infinity());
  std::vector<int> parent(blocked.size(), -1);
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> open;
  dist[static_cast<std::size_t>(source)] = 0.0;
  open.push({0.0, source});
  while (!open.empty()) {
    const auto [d, c] = open.top();
    open.pop();
    if (d > dist[static_cast<std::size_t>(c)]) continue;
    if (c == target) break;
    const int ci = c % nx, cj = c / nx;
    for (int dj = -1; dj <= 1; ++dj) {
      for (int di = -1; di <= 1; ++di) {
        const int i = ci + di, j = cj + dj;
        if ((di == 0 && dj == 0) || i < 0 || j < 0 || i >= nx || j >= ny) continue;
        const int n = j * nx + i;
        if (blocked[static_cast<std::size_t>(n)]) continue;
        const double nd = d + cell * std::hypot(di, dj);
        if (nd < dist[static_cast<std::size_t>(n)]) {
          dist[static_cast<std::size_t>(n)] = nd;
          parent[static_cast<std::size_t>(n)] = c;
          open.push({nd, n});
        }
      }
    }
  }
  if (!std::isfinite(dist[static_cast<std::size_t>(target)])) return std::nullopt;
  std::vector<Eigen::Vector2d> cells;
  for (int c = target; c != source; c = parent[static_cast<std::size_t>(c)]) {
    cells.push_back(centre(c % nx, c / nx));
  }
  std::reverse(cells.begin(), cells.end());
  cells.back() = to;

  // Pull taut: from each corner, the farthest grid point in straight sight.
  std::vector<Eigen::Vector2d> corners = {from};
  std::size_t at = 0;  // index in cells of the last corner (from = before cells[0])
  bool at_start = true;
  while (true) {
    const Eigen::Vector2d a = corners.back();
    std::size_t next = at_start ? 0 : at + 1;
    for (std::size_t k = cells.size(); k-- > (at_start ? 0 : at + 1);) {
      if (SegmentClear(s, a, cells[k], clearance)) {
        next = k;
        break;
      }
    }
    corners.push_back(cells[next]);
    if (next + 1 == cells.size()) break;
    at = next;
    at_start = false;
  }
  return corners;
}

}  // namespace galvaplan::optimal_control::detail
