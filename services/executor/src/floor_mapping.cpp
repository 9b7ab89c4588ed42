#include "floor_mapping.hpp"

#include <cmath>
#include <limits>
#include <optional>

#include <fmt/format.h>

namespace wpca::executor {

namespace {

double cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

}  // namespace

bool segments_cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c, const Eigen::Vector2d& d) {
  const double d1 = cross(b - a, c - a), d2 = cross(b - a, d - a), d3 = cross(d - c, a - c), d4 = cross(d - c, b - c);
  return ((d1 > 0) != (d2 > 0)) && ((d3 > 0) != (d4 > 0));
}

Expected<NextPoint> find_next_point(const wp::FloorScan& scan, const Eigen::Isometry3d& world_T_robot, const Eigen::Vector2d& start_near,
                                    const FloorMappingConfig& config) {
  const Eigen::Vector2d robot = world_T_robot.translation().head<2>();
  const std::size_t n = scan.boundary.size();
  std::vector<Eigen::Vector2d> at(n);
  std::vector<bool> usable(n);
  for (std::size_t i = 0; i < n; ++i) {
    const auto& e = scan.boundary[i];
    at[i] = (world_T_robot * Eigen::Vector3d(e.xy.x(), e.xy.y(), 0.0)).head<2>();
    bool beyond = false;  // §5.3.9: behind a virtual wall the floor is not the robot's
    for (const auto& [a, b] : config.virtual_walls) beyond |= segments_cross(robot, at[i], a, b);
    usable[i] = e.obstacle && !beyond;
  }
  // §5.3.2.4: start at the edge whose point is nearest the start point.
  std::size_t start = n;
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; ++i)
    if (usable[i] && (at[i] - start_near).norm() < best) best = (at[i] - start_near).norm(), start = i;
  if (start == n)
    return Error{ErrorCode::NotFound, fmt::format("next_point(): no floor boundary in view ({} edges, none against a wall or obstacle{})", n,
                                                  config.virtual_walls.empty() ? "" : " on this side of a virtual wall")};
  // Trace to the right while the next edge is the boundary too and no jump
  // edge (> 0.15 m) lies between. A trace that ends where it began (a jump
  // right after the start: a bench before the wall) steps over the break,
  // so that each call makes progress.
  std::size_t i = start;
  std::size_t traced = 1;
  while (i + 1 < n) {
    const bool broken = !usable[i + 1] || scan.boundary[i + 1].jump_before || (at[i + 1] - at[i]).norm() > config.jump_edge_m;
    if (!broken) {
      ++i, ++traced;
      continue;
    }
    if ((at[i] - start_near).norm() >= config.segment_m + 0.2) break;
    std::size_t j = i + 1;
    while (j < n && !usable[j]) ++j;
    if (j == n) break;
    i = j, ++traced;
  }
  NextPoint out;
  out.point = at[i];
  out.traced = traced;
  // p1: back along the traced boundary by the short segment's length.
  std::size_t k = i;
  while (k > start && (at[i] - at[k]).norm() < config.segment_m) --k;
  Eigen::Vector2d along = at[i] - at[k];
  if (along.norm() < 0.05) {
    // One edge only: take the boundary as square to the line of sight.
    const Eigen::Vector2d sight = at[i] - robot;
    along = Eigen::Vector2d(sight.y(), -sight.x());
  }
  out.from = at[i] - along;
  // Eq. 5.2: n̂1 is p1p turned by -90° (towards the robot's side of a wall followed on the left).
  Eigen::Vector2d n1 = Eigen::Vector2d(along.y(), -along.x()).normalized();
  if (n1.dot(robot - out.point) < 0 && along.norm() < 0.05) n1 = -n1;
  // Beyond the thesis: where the boundary turns (a room's corner, the end of
  // a cabinet) p2 can land against the next wall. It must be clear of every
  // edge in view and, where the camera sees it, on seen floor; else n̂1 is
  // turned towards the robot (which stands on floor) until it is.
  const Eigen::Isometry3d robot_T_world = world_T_robot.inverse();
  auto clear = [&](const Eigen::Vector2d& s) {
    for (std::size_t j = 0; j < n; ++j)
      if (scan.boundary[j].obstacle && (at[j] - s).norm() < config.clearance_m) return false;
    const Eigen::Vector3d r = robot_T_world * Eigen::Vector3d(s.x(), s.y(), 0.0);
    const bool in_view = r.y() > 1.0 && std::abs(std::atan2(r.x(), r.y())) < 0.55;  // ±31°: inside the 70° field of view
    if (!in_view) return true;
    const float reach = static_cast<float>(scan.cell_m);
    for (const auto& f : scan.floor_xy)
      if (std::abs(f.x() - r.x()) <= reach && std::abs(f.y() - r.y()) <= reach) return true;
    return false;
  };
  const Eigen::Vector2d towards_robot = (robot - out.point).norm() > 1e-6 ? Eigen::Vector2d((robot - out.point).normalized()) : n1;
  Eigen::Vector2d chosen = n1;
  for (double t : {0.0, 0.25, 0.5, 0.75, 1.0}) {
    const Eigen::Vector2d dir = ((1 - t) * n1 + t * towards_robot).normalized();
    chosen = dir;
    if (clear(out.point + config.standoff_m * dir)) break;
  }
  n1 = chosen;
  out.stand = out.point + config.standoff_m * n1;
  const Eigen::Vector2d face = out.point - out.stand;
  out.face_yaw_rad = std::atan2(-face.x(), face.y());  // +Y forward at yaw ψ is (-sin ψ, cos ψ)
  return out;
}

namespace {

// The floor map as one padded grid of what a sight line meets: the map's
// window with view_max_m of unknown floor round it, and the cells beyond a
// virtual wall (seen from the robot) blocked like walls.
struct ViewGrid {
  enum : std::uint8_t { Unknown, Free, Blocked };
  double cell_m = 0.05;
  Eigen::Vector2d origin = Eigen::Vector2d::Zero();  // outer corner of cell (0, 0)
  std::int64_t gx0 = 0, gy0 = 0;                      // cell (0, 0)'s index in the map's infinite grid
  int width = 0, height = 0;
  std::vector<std::uint8_t> kind;
  std::vector<float> clearance_m;  // free cells: distance to the nearest cell not free

  ViewGrid(const mapping::FloorMap& map, const Eigen::Vector2d& robot, const FloorMappingConfig& config) {
    const GridMask free = map.mask(mapping::Occupancy::Free), occupied = map.mask(mapping::Occupancy::Occupied);
    cell_m = free.cell_m;
    const int pad = static_cast<int>(std::ceil(config.view_max_m / cell_m)) + 2;
    width = free.width + 2 * pad, height = free.height + 2 * pad;
    origin = free.origin_xy - Eigen::Vector2d::Constant(pad * cell_m);
    gx0 = std::llround(origin.x() / cell_m), gy0 = std::llround(origin.y() / cell_m);
    kind.assign(static_cast<std::size_t>(width) * static_cast<std::size_t>(height), Unknown);
    for (int y = 0; y < free.height; ++y)
      for (int x = 0; x < free.width; ++x)
        kind[index(x + pad, y + pad)] = free.at(x, y) ? Free : occupied.at(x, y) ? Blocked : Unknown;
    if (!config.virtual_walls.empty())
      for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x)
          for (const auto& [a, b] : config.virtual_walls)
            if (segments_cross(robot, center(x, y), a, b)) kind[index(x, y)] = Blocked;
    // Two-pass chamfer distance (1, √2) from every cell that is not free.
    const float inf = std::numeric_limits<float>::infinity(), d1 = static_cast<float>(cell_m), d2 = static_cast<float>(cell_m * std::sqrt(2.0));
    clearance_m.assign(kind.size(), inf);
    for (std::size_t i = 0; i < kind.size(); ++i)
      if (kind[i] != Free) clearance_m[i] = 0;
    auto relax = [&](int x, int y, int dx, int dy, float d) {
      if (x + dx < 0 || y + dy < 0 || x + dx >= width || y + dy >= height) return;
      float& here = clearance_m[index(x, y)];
      here = std::min(here, clearance_m[index(x + dx, y + dy)] + d);
    };
    for (int y = 0; y < height; ++y)
      for (int x = 0; x < width; ++x) relax(x, y, -1, 0, d1), relax(x, y, 0, -1, d1), relax(x, y, -1, -1, d2), relax(x, y, 1, -1, d2);
    for (int y = height; y-- > 0;)
      for (int x = width; x-- > 0;) relax(x, y, 1, 0, d1), relax(x, y, 0, 1, d1), relax(x, y, 1, 1, d2), relax(x, y, -1, 1, d2);
  }
  [[nodiscard]] std::size_t index(int x, int y) const { return static_cast<std::size_t>(y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x); }
  [[nodiscard]] Eigen::Vector2d center(int x, int y) const { return origin + cell_m * Eigen::Vector2d(x + 0.5, y + 0.5); }
  [[nodiscard]] std::optional<Eigen::Vector2i> cell_of(const Eigen::Vector2d& xy) const {
    const Eigen::Vector2d f = (xy - origin) / cell_m;
    if (!(f.x() >= 0 && f.y() >= 0 && f.x() < width && f.y() < height)) return std::nullopt;
    return Eigen::Vector2i(static_cast<int>(f.x()), static_cast<int>(f.y()));
  }
  [[nodiscard]] std::int64_t key(int x, int y) const { return ((gy0 + y) << 32) ^ static_cast<std::uint32_t>(gx0 + x); }

  // The unknown cells a view from `at` facing `yaw` would show: sight lines
  // across the field of view, stopped by walls and after view_unknown_run_m
  // of unknown floor; cells nearer than view_min_m are under the camera's view.
  template <class Visit>
  void cast(const Eigen::Vector2d& at, double yaw, const FloorMappingConfig& config, Visit&& visit) const {
    const double step = 0.7 * cell_m;
    const double ray_step = std::atan2(2.0 * cell_m, config.view_max_m);
    for (double a = -config.view_half_fov_rad; a <= config.view_half_fov_rad + 1e-9; a += ray_step) {
      const Eigen::Vector2d dir(-std::sin(yaw + a), std::cos(yaw + a));  // +Y forward at yaw ψ is (-sin ψ, cos ψ)
      double unknown_run = 0;
      for (double r = step; r <= config.view_max_m; r += step) {
        const auto c = cell_of(at + r * dir);
        if (!c) break;
        const std::uint8_t k = kind[index(c->x(), c->y())];
        if (k == Blocked) break;
        if (k == Free) {
          unknown_run = 0;
          continue;
        }
        unknown_run += step;
        if (unknown_run > config.view_unknown_run_m) break;
        if (r >= config.view_min_m) visit(c->x(), c->y());
      }
    }
  }
  // Whether the straight drive from `from` to `to` stays on free floor with
  // room for the robot (the cells right round the robot are under the
  // camera's blind spot and were crossed already).
  [[nodiscard]] bool path_clear(const Eigen::Vector2d& from, const Eigen::Vector2d& to, const FloorMappingConfig& config) const {
    const double length = (to - from).norm();
    for (double t = 0; t <= length; t += 0.5 * cell_m) {
      const Eigen::Vector2d p = from + (length > 0 ? t / length : 0.0) * (to - from);
      if (t < config.view_min_m) continue;
      const auto c = cell_of(p);
      if (!c || clearance_m[index(c->x(), c->y())] < config.view_path_clear_m) return false;
    }
    return true;
  }
};

}  // namespace

Expected<NextPoint> find_next_view(const mapping::FloorMap& map, const Eigen::Isometry3d& world_T_robot, const TriedCells& tried,
                                   const FloorMappingConfig& config) {
  if (map.count(mapping::Occupancy::Free) == 0) return Error{ErrorCode::NotFound, "next_view(): the floor map has no free floor yet"};
  const Eigen::Vector2d robot = world_T_robot.translation().head<2>();
  const ViewGrid grid(map, robot, config);
  const int stride = std::max(1, static_cast<int>(std::lround(config.view_step_m / grid.cell_m)));
  const double cell_area = grid.cell_m * grid.cell_m;
  constexpr int kHeadings = 16;
  std::vector<std::uint32_t> stamp(grid.kind.size(), 0);
  std::uint32_t current = 0;
  double best_score = -std::numeric_limits<double>::infinity();
  std::size_t best_gain = 0;
  NextPoint best;
  for (int y = 0; y < grid.height; y += stride)
    for (int x = 0; x < grid.width; x += stride) {
      if (grid.kind[grid.index(x, y)] != ViewGrid::Free || grid.clearance_m[grid.index(x, y)] < config.view_stand_clear_m) continue;
      const Eigen::Vector2d at = grid.center(x, y);
      if (!grid.path_clear(robot, at, config)) continue;
      const double drive_m = (at - robot).norm();
      for (int h = 0; h < kHeadings; ++h) {
        const double yaw = 2 * M_PI * h / kHeadings;
        ++current;
        std::size_t gain = 0;
        grid.cast(at, yaw, config, [&](int cx, int cy) {
          const std::size_t i = grid.index(cx, cy);
          if (stamp[i] == current || tried.contains(grid.key(cx, cy))) return;
          stamp[i] = current, ++gain;
        });
        const double score = static_cast<double>(gain) * cell_area - config.view_cost_per_m * drive_m;
        if (score > best_score && static_cast<double>(gain) * cell_area >= config.view_min_gain_m2) {
          best_score = score, best_gain = gain;
          best.stand = at;
          best.face_yaw_rad = yaw;
        }
      }
    }
  if (best_gain == 0)
    return Error{ErrorCode::NotFound, fmt::format("next_view(): no view in reach shows {:.2f} m2 of unmapped floor", config.view_min_gain_m2)};
  const Eigen::Vector2d forward(-std::sin(best.face_yaw_rad), std::cos(best.face_yaw_rad));
  best.point = best.stand + 0.5 * (config.view_min_m + config.view_max_m) * forward;
  best.from = best.stand;
  best.traced = best_gain;
  return best;
}

std::vector<std::int64_t> view_cells(const mapping::FloorMap& map, const NextPoint& view, const FloorMappingConfig& config) {
  std::vector<std::int64_t> out;
  if (map.count(mapping::Occupancy::Free) == 0) return out;
  const ViewGrid grid(map, view.stand, config);
  grid.cast(view.stand, view.face_yaw_rad, config, [&](int x, int y) { out.push_back(grid.key(x, y)); });
  return out;
}

}  // namespace wpca::executor
