#pragma once
// Floor mapping's geometry (thesis §5.3.2.4-5): the next point of the floor
// boundary by left-wall following, and where to stand to look at it. The
// skills of examples/plans/map_floor.wp (skills.cpp) call these.
#include <cstdint>
#include <optional>
#include <unordered_set>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

#include "wpca/core/expected.hpp"
#include "wpca/core/wp_set.hpp"
#include "wpca/mapping/floor_map.hpp"

namespace wpca::executor {

struct FloorMappingConfig {
  double standoff_m = 1.5;        // §5.3.2.5: d, neither too near for depth nor too far for noise
  double jump_edge_m = 0.15;      // §5.3.2.4: a jump edge ends the trace
  double segment_m = 0.3;         // p1 lies this far back along the boundary from p (the short segment p1p)
  double clearance_m = 0.5;       // p2 at least this far from every boundary edge in view (the robot's radius and a margin)
  double near_start_m = 1.0;      // near_start(): the next point this close to the first one ...
  double min_travel_m = 6.0;      // ... after driving at least this far ...
  std::size_t min_points = 6;     // ... and this many next points (not in the first iterations, §5.3.8) ...
  // ... with the boundary turned at least 250° clockwise: once round the
  // room. Not 360°: the turn counts from the first next point's boundary
  // direction to the last one's, so a lap that comes back just before the
  // corner it started after has turned 270°.
  double lap_turn_rad = 4.363;
  // A lap that has not closed after this much turning or this many points
  // is given up (the trace circles an island: a pillar, a bench in the
  // middle of a hall); the views after the lap map the rest.
  double give_up_turn_rad = 18.85;  // 3 x 360°
  std::size_t give_up_points = 80;
  // Software walls (§5.3.9): segments in the world frame the boundary may
  // not cross (a corridor's mouth): the floor beyond one is not followed.
  std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> virtual_walls;
  // next_point() fails (and the plan looks elsewhere) when the trace ends
  // this close to the last next point: the boundary beyond is out of view
  // (behind a pillar, past the field of view) and standing still will not show it.
  double min_progress_m = 0.3;

  // After the lap (beyond the thesis, whose lap maps the floor the walls'
  // stand-off shows): views of the floor the lap did not see, behind
  // furniture or in the middle of a wide hall, until none is worth a look.
  double view_min_m = 0.7;          // the nearest floor the tilted Kinect sees ahead
  double view_max_m = 3.5;          // the farthest floor cell counted as seen
  double view_half_fov_rad = 0.55;  // ±31°: inside the Kinect's 70° field of view
  double view_unknown_run_m = 1.0;  // a sight line counts at most this far into unknown floor
  double view_stand_clear_m = 0.4;  // a stand point this far from anything not seen free
  double view_path_clear_m = 0.25;  // the straight path there this far (the robot's radius 0.17 m and a margin)
  double view_step_m = 0.25;        // stand points on this grid
  double view_min_gain_m2 = 0.15;   // a view must show at least this much unmapped floor
  double view_cost_per_m = 0.03;    // m² of gain a metre of driving is worth
  std::size_t max_views = 40;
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

// The floor a view has counted (cells of the map's grid, by index): a view
// is not chosen again for floor that stayed unmapped after a look at it.
using TriedCells = std::unordered_set<std::int64_t>;

// The next view after the lap: a stand point on floor the map has free,
// reached in a straight line over free floor, and the heading there that
// shows the most floor the map does not know yet next to floor it does
// (behind furniture, beyond the stand-off of the walls), for the least
// driving. `point` is the middle of the view, `traced` the unknown cells it
// counts. NotFound when no view shows view_min_gain_m2; the view's cells go
// into `tried`.
[[nodiscard]] Expected<NextPoint> find_next_view(const mapping::FloorMap& map, const Eigen::Isometry3d& world_T_robot, const TriedCells& tried,
                                                 const FloorMappingConfig& config);
// The cells find_next_view counted for `view` (to add to TriedCells once it is taken).
[[nodiscard]] std::vector<std::int64_t> view_cells(const mapping::FloorMap& map, const NextPoint& view, const FloorMappingConfig& config);

// Whether segment a-b crosses segment c-d.
[[nodiscard]] bool segments_cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c, const Eigen::Vector2d& d);

}  // namespace wpca::executor
