#include "floor_mapping.hpp"

#include <cmath>
#include <limits>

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

}  // namespace wpca::executor
