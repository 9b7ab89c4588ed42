#include "wpca/robot/sim/free_floor.hpp"

#include <algorithm>
#include <cmath>

namespace wpca::robot::sim {

namespace {

double segment_distance(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (p - (a + t * ab)).norm();
}

double cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

// Whether segments pq and ab cross (touching counts: a wall is not a gap).
bool crosses(const Eigen::Vector2d& p, const Eigen::Vector2d& q, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const double d1 = cross(q - p, a - p), d2 = cross(q - p, b - p);
  const double d3 = cross(b - a, p - a), d4 = cross(b - a, q - a);
  return d1 * d2 <= 0 && d3 * d4 <= 0 && !(d1 == 0 && d2 == 0);
}

}  // namespace

GridMask reachable_floor(const World& world, const Eigen::Vector2d& start_xy, double robot_radius_m, double cell_m,
                         const std::vector<VirtualWall>& virtual_walls) {
  if (!(cell_m > 0) || world.outline().empty()) return {};
  Eigen::Vector2d lo = world.outline().front(), hi = lo;
  for (const auto& p : world.outline()) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  // One cell of margin around the outline.
  const Eigen::Vector2d origin = lo - Eigen::Vector2d::Constant(cell_m);
  GridMask fits = GridMask::zeros(origin, cell_m, static_cast<int>(std::ceil((hi.x() - lo.x()) / cell_m)) + 2,
                                  static_cast<int>(std::ceil((hi.y() - lo.y()) / cell_m)) + 2);
  GridMask reached = fits, covered = fits;
  for (int iy = 0; iy < fits.height; ++iy)
    for (int ix = 0; ix < fits.width; ++ix) {
      const Eigen::Vector2d c = fits.center(ix, iy);
      bool ok = world.inside(c) && !world.collides(c, robot_radius_m);
      // A virtual wall blocks like a wall: the disc keeps its radius off it.
      for (const auto& [a, b] : virtual_walls) ok = ok && segment_distance(c, a, b) >= robot_radius_m;
      fits.set(ix, iy, ok);
    }

  const auto start = fits.cell_of(start_xy);
  if (!start || !fits.at(start->x(), start->y())) return covered;  // all zeros: the disc does not fit there
  // Flood fill, 4-connected; a step whose centre path crosses a virtual wall
  // is no step (a radius smaller than half a cell could slip through otherwise).
  std::vector<Eigen::Vector2i> queue{*start};
  reached.set(start->x(), start->y());
  const Eigen::Vector2i steps[4] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
  for (std::size_t k = 0; k < queue.size(); ++k) {
    const Eigen::Vector2i at = queue[k];
    for (const auto& s : steps) {
      const Eigen::Vector2i next = at + s;
      if (!fits.at(next.x(), next.y()) || reached.at(next.x(), next.y())) continue;
      const Eigen::Vector2d p = fits.center(at.x(), at.y()), q = fits.center(next.x(), next.y());
      if (std::any_of(virtual_walls.begin(), virtual_walls.end(), [&](const VirtualWall& w) { return crosses(p, q, w.first, w.second); }))
        continue;
      reached.set(next.x(), next.y());
      queue.push_back(next);
    }
  }

  // The floor the disc sweeps. Reachable centres stop up to a cell short of
  // the true limit (clearance r), so the disc is widened by half a cell to
  // make the area unbiased, and clipped to free floor (a cell centre on no
  // wall, obstacle or virtual wall's far side).
  const double reach = robot_radius_m + 0.5 * cell_m;
  const int n = static_cast<int>(std::ceil(reach / cell_m));
  std::vector<Eigen::Vector2i> disc;
  for (int dy = -n; dy <= n; ++dy)
    for (int dx = -n; dx <= n; ++dx)
      if (std::hypot(dx, dy) * cell_m <= reach) disc.emplace_back(dx, dy);
  for (const auto& at : queue)
    for (const auto& d : disc) {
      const Eigen::Vector2i c = at + d;
      if (!covered.in_grid(c.x(), c.y()) || covered.at(c.x(), c.y())) continue;
      const Eigen::Vector2d xy = covered.center(c.x(), c.y());
      if (!world.inside(xy) || world.collides(xy, 1e-9)) continue;
      const Eigen::Vector2d from = covered.center(at.x(), at.y());
      if (std::any_of(virtual_walls.begin(), virtual_walls.end(), [&](const VirtualWall& w) { return crosses(from, xy, w.first, w.second); }))
        continue;
      covered.set(c.x(), c.y());
    }
  return covered;
}

}  // namespace wpca::robot::sim
