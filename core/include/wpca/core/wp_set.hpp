#pragma once
// The WP primitives of one depth frame (thesis §3.6.3): planes [R×R] = e ≀ R²,
// lines R = e ≀ R (plane pairs), points e (plane triples), cylinders O ≀ R,
// and the world frame e ≀ [R×R] ≀ Z3 (Algorithms 5-7), all in the robot
// frame. Plain shape values: perception makes them, beliefs revise with
// them, the executor and the DDS adapters read them; none of those needs
// perception (PCL) to name them.

#include <array>
#include <cstddef>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "wpca/core/geometry.hpp"

namespace wpca::wp {

// n·x = offset_m (geom::Plane): n unit and oriented towards the sensor; offset_m
// is the distance to the origin when n points away from it.
struct Plane : geom::Plane {
  double rms_m = 0.0;          // RMS point-to-plane distance (its uncertainty, §3.6.7 state 14)
  std::size_t support = 0;     // inlier count
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  double area_m2 = 0.0;        // from the inliers' extent in the plane: extent_m.x() * extent_m.y()
  // The inliers' in-plane extent (5th-95th percentile, scaled to the full
  // width) along extent_axis (the direction of most spread) and along
  // normal × extent_axis.
  Eigen::Vector2d extent_m = Eigen::Vector2d::Zero();
  Eigen::Vector3d extent_axis = Eigen::Vector3d::UnitX();
  std::vector<int> pixels;     // inlier pixel indices (row-major)
};

// A cylinder O ≀ R (a circle's rotation group wreathed with translation along
// the axis): pillars, a tunnel's curved wall. Found by the organized
// segmenter from regions that are smooth but not flat (CAPE, Proença & Gao 2018).
struct Cylinder {
  Eigen::Vector3d axis_point = Eigen::Vector3d::Zero();  // on the axis, at the middle of the inliers' extent along it
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();       // unit
  double radius_m = 0.0;
  double length_m = 0.0;       // the inliers' extent along the axis
  double rms_m = 0.0;          // RMS radial residual
  std::size_t support = 0;
  double area_m2 = 0.0;        // the seen part of the surface
  bool convex = true;          // seen from outside (a pillar) or inside (a tunnel)
  std::vector<int> pixels;
};

struct Line : geom::Line {  // point + t·direction, direction unit
  int plane_a = -1, plane_b = -1;
  double uncertainty = 0.0;          // from the two planes' RMS errors
  // The segment both planes' inliers support: point + t·direction for t in
  // [t_min, t_max], where the two planes' ranges of t (2nd-98th percentile
  // over each plane's inliers within 3 cm of the line) overlap. bounded =
  // false (and t_min = t_max = 0) when fewer than 20 inliers lie that close
  // (or fewer than 5 of one plane), or the ranges do not overlap: the line is
  // then only the planes' intersection.
  double t_min = 0.0, t_max = 0.0;
  bool bounded = false;
  [[nodiscard]] Eigen::Vector3d start() const { return point + t_min * direction; }
  [[nodiscard]] Eigen::Vector3d end() const { return point + t_max * direction; }
};

struct Point {
  Eigen::Vector3d position;
  int plane_a = -1, plane_b = -1, plane_c = -1;
  double uncertainty = 0.0;
  // How the three planes meet here (classify_corner): only a concave corner,
  // the inside of a room's corner, can be the world frame (§3.6.7).
  geom::CornerKind corner = geom::CornerKind::Unknown;
};

struct WorldFrame {
  Eigen::Isometry3d robot_T_world = Eigen::Isometry3d::Identity();  // columns: x, y, z axes; origin = corner
  std::array<int, 3> planes{-1, -1, -1};
  double score = 0.0;                   // corner-locale score: fraction of the sphere's points on the three planes
  std::array<double, 3> uncertainty{};  // the three planes' RMS errors (Algorithm 7 line 16)
};

// A world-frame candidate (two upright, orthogonal walls and the floor)
// that find_world_frame turned down, and why: "plane 3 continues 0.80 m
// past plane 5 (a T-junction, not a corner)".
struct RejectedCorner {
  int plane_a = -1, plane_b = -1;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // where the three planes' equations meet
  std::string reason;
};

// The floor of one frame (thesis §5.3.2), in the robot frame on the floor
// (z = 0): where floor was seen, and where it ends. Perception makes it from
// the cleaned floor (§5.3.2.1-2: every point within the floor margin of the
// floor plane); the belief store lays it into the floor map with the pose.
struct FloorScan {
  // Floor points (§5.3.2.2): the centre of every cell_m x cell_m cell of the
  // robot frame's floor that holds at least one floor point, each once.
  double cell_m = 0.05;
  std::vector<Eigen::Vector2f> floor_xy;
  // The floor boundary (§5.3.2.3, Algorithm 8) traced left to right across
  // the image (§5.3.2.4): per image column band, the farthest floor point of
  // the floor run that starts at the image bottom, and what ends it.
  struct Edge {
    Eigen::Vector2f xy = Eigen::Vector2f::Zero();
    float range_m = 0.0f;  // horizontal distance from the robot centre
    // An obstacle or a wall rises just beyond it (the boundary proper); false:
    // the floor goes out of view, out of range, or into missing depth there.
    bool obstacle = false;
    // Its range differs from the previous edge's by more than the jump-edge
    // threshold (0.15 m, §5.3.2.4), or the previous band had no edge.
    bool jump_before = false;
  };
  std::vector<Edge> boundary;  // ordered from the image's left to its right
  [[nodiscard]] bool empty() const { return floor_xy.empty() && boundary.empty(); }
};

enum class Status { Ok, EmptyFrame, NoPlanes, NoFloor };

struct WpSet {
  Status status = Status::Ok;
  std::string message;
  std::vector<Plane> planes;
  std::vector<Cylinder> cylinders;
  std::vector<Line> lines;
  std::vector<Point> points;
  int floor = -1;  // index into planes
  std::optional<WorldFrame> world_frame;
  std::vector<RejectedCorner> rejected_corners;  // this process only: not on the wire
  // The robot's path straight ahead (+Y, a corridor as wide as the robot):
  // where the first obstacle is, and how far the floor is seen without a gap
  // (a jump edge, §5.3: stairs, a drop). Infinite / 0 when nothing is seen.
  double clear_ahead_m = std::numeric_limits<double>::infinity();
  double floor_ahead_m = 0.0;
  FloorScan floor_scan;  // empty when the frame has no floor
};

[[nodiscard]] const char* status_name(Status s);
[[nodiscard]] const char* corner_kind_name(geom::CornerKind k);  // "unknown", "concave", "convex"


}  // namespace wpca::wp
