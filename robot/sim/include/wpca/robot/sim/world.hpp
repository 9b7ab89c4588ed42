#pragma once
// A simulated environment built from a `world` declaration (DESIGN §6):
// planar polygons (floor, walls, box faces, planes) and vertical cylinders
// (pillars), each with a colour and a texture, in a BVH for ray casting.

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "wpca/wplang/ast.hpp"
#include "wpca/core/expected.hpp"
#include "wpca/core/geometry.hpp"

namespace wpca::robot::sim {

enum class Texture { Plain, Checker, Stripes, Bricks };

struct Material {
  Eigen::Vector3f colour{0.8f, 0.8f, 0.8f};  // linear RGB in [0, 1]
  Texture texture = Texture::Plain;
};

// A planar polygon (convex or not) on its supporting plane n·x = offset_m
// (geom::Plane; n unit, facing the room where that is known).
struct Polygon : geom::Plane {
  std::string name;
  std::vector<Eigen::Vector3d> vertices;
  Material material;
  Eigen::Vector3d u_axis, v_axis;  // in-plane axes for texture coordinates
  std::vector<Eigen::Vector2d> local;  // vertices in (u, v) from vertices[0]
};

struct Cylinder {
  std::string name;
  Eigen::Vector2d center;
  double radius_m = 0.3;
  double height_m = 2.5;
  Material material;
};

// A concave corner of the room where two walls meet the floor: the true
// candidates for the world frame (thesis §3.6.7, Algorithm 7).
struct RoomCorner {
  Eigen::Vector3d position;        // on the floor (z = 0)
  Eigen::Vector3d x_axis, y_axis;  // horizontal unit inward normals of the two walls; x × y = +z
};

struct Hit {
  double t = 0.0;  // ray parameter
  Eigen::Vector3d normal;
  Eigen::Vector3f colour;
  int primitive = -1;
};

class World {
 public:
  // Builds the world named `name` (or the first) from a checked program.
  static Expected<World> from_program(const lang::Program& program, const std::string& name = "");
  // Reads, compiles and builds a .wp file.
  static Expected<World> load(const std::string& path, const std::string& name = "");

  // The nearest hit in (1e-6, t_max) through the BVH. Of hits at the same t
  // the primitive met first wins: the lowest ray_rank().
  [[nodiscard]] std::optional<Hit> intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double t_max) const;
  // Per primitive id (polygons first, then cylinders offset by the polygon
  // count, as Hit::primitive): its place in intersect()'s traversal, the tie rule.
  [[nodiscard]] const std::vector<int>& ray_rank() const { return ray_rank_; }
  // Whether a disc of `radius` at `xy` overlaps a wall or an obstacle (bumps).
  [[nodiscard]] bool collides(const Eigen::Vector2d& xy, double radius) const;
  // Whether `xy` lies inside the room outline (the world's floor), walls and obstacles aside.
  [[nodiscard]] bool inside(const Eigen::Vector2d& xy) const;

  [[nodiscard]] const std::string& name() const { return name_; }
  [[nodiscard]] const std::vector<Polygon>& polygons() const { return polygons_; }
  [[nodiscard]] const std::vector<Cylinder>& cylinders() const { return cylinders_; }
  // The room outline on the floor (z = 0), counter-clockwise.
  [[nodiscard]] const std::vector<Eigen::Vector2d>& outline() const { return outline_; }
  [[nodiscard]] double wall_height_m() const { return wall_height_m_; }
  // The outline's vertices whose interior angle is < 180° (concave as seen
  // from inside), in outline order. x_axis is the inward normal of the wall
  // arriving at the vertex, y_axis that of the wall leaving it; they are
  // orthogonal only where the walls are.
  [[nodiscard]] std::vector<RoomCorner> room_corners() const;
  // True planes of the world (floor and walls) for ground-truth checks.
  [[nodiscard]] std::vector<const Polygon*> structural_planes() const;

 private:
  void build_bvh();
  struct Node {
    Eigen::AlignedBox3d box;
    int left = -1, right = -1;  // children, or -1 for a leaf
    int first = 0, count = 0;   // leaf: range in order_
  };
  std::string name_;
  std::vector<Polygon> polygons_;
  std::vector<Cylinder> cylinders_;
  std::vector<Eigen::Vector2d> outline_;
  double wall_height_m_ = 2.5;
  std::vector<Node> nodes_;
  std::vector<int> order_;  // primitive ids: polygons first, then cylinders (offset by polygon count)
  std::vector<Eigen::AlignedBox3d> boxes_;
  std::vector<int> ray_rank_;  // by primitive id
  std::vector<Eigen::AlignedBox2d> obstacles_;  // footprints of boxes and pillars, for bumps
  std::vector<double> obstacle_yaw_;
};

}  // namespace wpca::robot::sim
