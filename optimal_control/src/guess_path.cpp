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
// Finer for the separation proof. The proof is sound at any resolution (a cell that holds a free
// point is never wholly covered, so every free path crosses free cells only); the resolution
// decides how narrow a closed ring can be and still be found closed.
constexpr int kCellsForSeparation = 400;

}  // namespace

bool SegmentClear(const model::Scenario& s, const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                  double clearance) {
  if (s.chamber && !(s.chamber->Contains(a) && s.chamber->Contains(b))) return false;
  for (const model::Obstacle& o : s.obstacles) {
    if (model::SegmentDistance(a, b, o.centre) < o.radius + clearance) return false;
  }
  return true;
}

namespace {

// A grid over the chamber, or without one over the box round the ends and the obstacles plus
// `pad`; `cells` along its longer side. Nodes at lo + (i, j) · cell.
struct Grid {
  Eigen::Vector2d lo;
  double cell = 0.0;
  int nx = 0, ny = 0;
  Eigen::Vector2d Centre(int i, int j) const { return lo + cell * Eigen::Vector2d(i, j); }
  int Nearest(const Eigen::Vector2d& p) const {
    const int i = std::clamp(static_cast<int>(std::lround((p.x() - lo.x()) / cell)), 0, nx - 1);
    const int j = std::clamp(static_cast<int>(std::lround((p.y() - lo.y()) / cell)), 0, ny - 1);
    return j * nx + i;
  }
};

std::optional<Grid> MakeGrid(const model::Scenario& s, const Eigen::Vector2d& from,
                             const Eigen::Vector2d& to, int cells, double pad) {
  Eigen::Vector2d lo = from.cwiseMin(to), hi = from.cwiseMax(to);
  if (s.chamber) {
    lo = {s.chamber->x_min, s.chamber->y_min};
    hi = {s.chamber->x_max, s.chamber->y_max};
  } else {
    for (const model::Obstacle& o : s.obstacles) {
      lo = lo.cwiseMin(o.centre - Eigen::Vector2d::Constant(o.radius));
      hi = hi.cwiseMax(o.centre + Eigen::Vector2d::Constant(o.radius));
    }
    lo -= Eigen::Vector2d::Constant(pad);
    hi += Eigen::Vector2d::Constant(pad);
  }
  const Eigen::Vector2d extent = hi - lo;
  Grid g;
  g.lo = lo;
  g.cell = extent.maxCoeff() / cells;
  if (!(g.cell > 0.0) || !std::isfinite(g.cell)) return std::nullopt;
  g.nx = std::max(2, static_cast<int>(std::ceil(extent.x() / g.cell)) + 1);
  g.ny = std::max(2, static_cast<int>(std::ceil(extent.y() / g.cell)) + 1);
  return g;
}

// 8-connected shortest paths from `source` over the cells not blocked (Dijkstra; ties broken by
// cell index, so the result is deterministic). Returns each cell's parent (−1: not reached).
std::vector<int> ShortestPaths(const Grid& g, const std::vector<char>& blocked, int source,
                               int target) {
  std::vector<double> dist(blocked.size(), std::numeric_limits<double>::infinity());
  std::vector<int> parent(blocked.size(), -1);
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> open;
  dist[static_cast<std::size_t>(source)] = 0.0;
  parent[static_cast<std::size_t>(source)] = source;
  open.push({0.0, source});
  while (!open.empty()) {
    const auto [d, c] = open.top();
    open.pop();
    if (d > dist[static_cast<std::size_t>(c)]) continue;
    if (c == target) break;
    const int ci = c % g.nx, cj = c / g.nx;
    for (int dj = -1; dj <= 1; ++dj) {
      for (int di = -1; di <= 1; ++di) {
        const int i = ci + di, j = cj + dj;
        if ((di == 0 && dj == 0) || i < 0 || j < 0 || i >= g.nx || j >= g.ny) continue;
        const int n = j * g.nx + i;
        if (blocked[static_cast<std::size_t>(n)]) continue;
        const double nd = d + g.cell * std::hypot(di, dj);
        if (nd < dist[static_cast<std::size_t>(n)]) {
          dist[static_cast<std::size_t>(n)] = nd;
          parent[static_cast<std::size_t>(n)] = c;
          open.push({nd, n});
        }
      }
    }
  }
  return parent;
}

}  // namespace

bool ProvablySeparated(const model::Scenario& s, const Eigen::Vector2d& from,
                       const Eigen::Vector2d& to, double margin) {
  const std::optional<Grid> grid = MakeGrid(s, from, to, kCellsForSeparation, 1e-3 + margin);
  if (!grid || s.obstacles.empty()) return false;
  const Grid& g = *grid;
  // Blocked only when one grown disc covers the whole cell (its farthest corner inside).
  const double half_diagonal = g.cell * std::sqrt(0.5);
  std::vector<char> blocked(static_cast<std::size_t>(g.nx) * g.ny, 0);
  for (int j = 0; j < g.ny; ++j) {
    for (int i = 0; i < g.nx; ++i) {
      const Eigen::Vector2d p = g.Centre(i, j);
      for (const model::Obstacle& o : s.obstacles) {
        if ((p - o.centre).norm() + half_diagonal < o.radius + margin) {
          blocked[static_cast<std::size_t>(j * g.nx + i)] = 1;
          break;
        }
      }
    }
  }
  const int source = g.Nearest(from), target = g.Nearest(to);
  blocked[static_cast<std::size_t>(source)] = blocked[static_cast<std::size_t>(target)] = 0;
  return ShortestPaths(g, blocked, source, target)[static_cast<std::size_t>(target)] < 0;
}

std::optional<std::vector<Eigen::Vector2d>> GridPolyline(const model::Scenario& s,
                                                         const Eigen::Vector2d& from,
                                                         const Eigen::Vector2d& to,
                                                         double clearance) {
  const std::optional<Grid> grid = MakeGrid(s, from, to, kCellsAlongLongerSide, 1e-3 + clearance);
  if (!grid) return std::nullopt;
  const Grid& g = *grid;
  std::vector<char> blocked(static_cast<std::size_t>(g.nx) * g.ny, 0);
  for (int j = 0; j < g.ny; ++j) {
    for (int i = 0; i < g.nx; ++i) {
      const Eigen::Vector2d p = g.Centre(i, j);
      bool b = s.chamber && !s.chamber->Contains(p);
      for (const model::Obstacle& o : s.obstacles) {
        b = b || (p - o.centre).norm() < o.radius + clearance;
      }
      blocked[static_cast<std::size_t>(j * g.nx + i)] = b;
    }
  }
  const int source = g.Nearest(from), target = g.Nearest(to);
  if (source == target) return std::vector<Eigen::Vector2d>{from, to};
  blocked[static_cast<std::size_t>(source)] = blocked[static_cast<std::size_t>(target)] = 0;
  const std::vector<int> parent = ShortestPaths(g, blocked, source, target);
  if (parent[static_cast<std::size_t>(target)] < 0) return std::nullopt;
  std::vector<Eigen::Vector2d> cells;
  for (int c = target; c != source; c = parent[static_cast<std::size_t>(c)]) {
    cells.push_back(g.Centre(c % g.nx, c / g.nx));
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
