#pragma once
// Floor mapping's geometry (thesis §5.3.2.4-5): the next point of the floor
// boundary by left-wall following, and where to stand to look at it. The
// skills of examples/plans/map_floor.wp (skills.cpp) call these.
#include <optional>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

#include "wpca/core/expected.hpp"
#include "wpca/core/wp_set.hpp"

namespace wpca::executor {

struct FloorMappingConfig {
  double standoff_m = 1.5;        // §5.3.2.5: d, neither too near for depth nor too far for noise
  double jump_edge_m = 0.15;      // §5.3.2.4: a jump edge ends the trace
  double segment_m = 0.3;         // p1 lies this far back along the boundary from p (the short segment p1p)
  double clearance_m = 0.5;       // p2 at least this far from every boundary edge in view (the robot's radius and a margin)
  double near_start_m = 1.0;      // near_start(): the next point this close to the first one ...
  double min_travel_m = 6.0;      // ... after driving at least this far ...
  std::size_t min_points = 6;     // ... and this many next points (not in the first iterations, §5.3.8) ...
  double lap_turn_rad = 5.236;    // ... with the boundary turned at least 300° clockwise: once round the room
  // Software walls (§5.3.9): segments in the world frame the boundary may
  // not cross (a corridor's mouth): the floor beyond one is not followed.
  std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> virtual_walls;
};

// A next point (§5.3.2.4) and its action set's goal (§5.3.2.5), in the world
// frame (x, y on the floor).
struct NextPoint {
  Eigen::Vector2d point = Eigen::Vector2d::Zero();   // p: the right-most traced boundary point
  Eigen::Vector2d from = Eigen::Vector2d::Zero();    // p1: back along the boundary
  Eigen::Vector2d stand = Eigen::Vector2d::Zero();   // p2 = p + d n̂1 (Eq. 5.2)
  double face_yaw_rad = 0.0;                         // the yaw at p2 that looks at p (+Y towards it)
  std::size_t traced = 0;                            // boundary edges followed
};

// The next point of `scan` (robot frame) seen from world_T_robot: the trace
// starts at the obstacle edge nearest `start_near` (the last next point; the
// world origin at first) and follows the boundary to the right until it
// ends, leaves the obstacles (floor runs out of view), jumps by more than
// jump_edge_m, or crosses a virtual wall. An Error says why there is none.
[[nodiscard]] Expected<NextPoint> find_next_point(const wp::FloorScan& scan, const Eigen::Isometry3d& world_T_robot,
                                                  const Eigen::Vector2d& start_near, const FloorMappingConfig& config);

// Whether segment a-b crosses segment c-d.
[[nodiscard]] bool segments_cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c, const Eigen::Vector2d& d);

}  // namespace wpca::executor
