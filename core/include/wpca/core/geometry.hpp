#pragma once
// Small geometry value types shared by the simulator, perception and the
// ground-truth checks (Sophus style: plain values, passed as const&). Poses
// are Eigen::Isometry3d named frame_T_frame (world_T_robot).

#include <Eigen/Geometry>

namespace wpca::geom {

// The plane n·x = offset_m with a unit normal n.
struct Plane {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double offset_m = 0.0;

  // Signed distance of x (positive on the side the normal points to).
  [[nodiscard]] double distance(const Eigen::Vector3d& x) const { return normal.dot(x) - offset_m; }
  // The same plane in frame a, given a_T_b and the plane in frame b.
  [[nodiscard]] Plane transformed(const Eigen::Isometry3d& a_T_b) const {
    const Eigen::Vector3d n = a_T_b.linear() * normal;
    return {n, offset_m + n.dot(a_T_b.translation())};
  }
};

// The line point + t·direction with a unit direction.
struct Line {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  Eigen::Vector3d direction = Eigen::Vector3d::UnitX();

  [[nodiscard]] double distance(const Eigen::Vector3d& x) const { return (x - point).cross(direction).norm(); }
};

// How three planes meet at their common point (thesis §3.6.7): a concave
// corner is the inside of a room's corner, a world-frame candidate; a convex
// one is a box's or pillar's outer corner. The same order as
// wpca::msg::CornerKind in idl/wpca.idl.
enum class CornerKind : unsigned char { Unknown, Concave, Convex };

}  // namespace wpca::geom
