#pragma once
// Hand-made WP sets for the belief store tests: planes given in the world
// frame, seen from a robot pose (perception reports the robot frame).

#include <cmath>
#include <string>
#include <vector>

#include "wpca/beliefs/store.hpp"
#include "wpca/core/wp_set.hpp"
#include "wpca/wplang/compiler.hpp"

namespace wpca::beliefs::test {

struct WorldPlane {
  Eigen::Vector3d normal;  // unit, facing the robot
  double offset_m;         // n·x = offset_m
  Eigen::Vector3d centroid;
  double area_m2;
  double rms_m = 0.01;
  double width_m = 0.0;  // across the floor (upright planes); 0: a square of area_m2
};

inline wp::Plane seen(const WorldPlane& w, const Eigen::Isometry3d& world_T_robot) {
  wp::Plane p;
  const Eigen::Isometry3d robot_T_world = world_T_robot.inverse();
  static_cast<geom::Plane&>(p) = geom::Plane{w.normal.normalized(), w.offset_m}.transformed(robot_T_world);
  p.centroid = robot_T_world * w.centroid;
  p.area_m2 = w.area_m2;
  // Extent along the plane's horizontal direction first, as perception
  // reports it (extent_m along extent_axis, then along normal x extent_axis).
  const double width = w.width_m > 0 ? w.width_m : std::sqrt(w.area_m2);
  Eigen::Vector3d across = Eigen::Vector3d::UnitZ().cross(w.normal.normalized());
  if (across.norm() < 1e-6) across = Eigen::Vector3d::UnitX();
  p.extent_axis = robot_T_world.linear() * across.normalized();
  p.extent_m = Eigen::Vector2d(width, w.area_m2 / width);
  p.rms_m = w.rms_m;
  p.support = 1000;
  return p;
}

// A 5 x 4 m room's floor and walls (normals into the room).
inline WorldPlane floor_plane() { return {{0, 0, 1}, 0.0, {2.5, 2.0, 0}, 20.0}; }
inline WorldPlane west_wall() { return {{1, 0, 0}, 0.0, {0, 2.0, 1.25}, 10.0}; }
inline WorldPlane east_wall() { return {{-1, 0, 0}, -5.0, {5, 2.0, 1.25}, 10.0}; }
inline WorldPlane south_wall() { return {{0, 1, 0}, 0.0, {2.5, 0, 1.25}, 12.5}; }
inline WorldPlane north_wall() { return {{0, -1, 0}, -4.0, {2.5, 4, 1.25}, 12.5}; }

inline Eigen::Isometry3d robot_at(double x, double y, double yaw_rad) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(x, y, 0);
  return T;
}

inline Observation frame(std::uint64_t seq, const std::vector<WorldPlane>& planes, const Eigen::Isometry3d& world_T_robot,
                         bool with_world_frame = false, bool odometry = true, const std::string& robot = "r1") {
  Observation o;
  o.robot_id = robot;
  o.seq = seq;
  for (const auto& w : planes) o.wps.planes.push_back(seen(w, world_T_robot));
  for (std::size_t i = 0; i < planes.size(); ++i)
    if (planes[i].normal.z() > 0.9 && std::abs(planes[i].offset_m) < 1e-9) o.wps.floor = static_cast<int>(i);
  if (with_world_frame) {
    wp::WorldFrame f;
    f.robot_T_world = world_T_robot.inverse();  // the world frame is the (0,0) corner
    f.planes = {0, 1, 2};
    f.uncertainty = {0.01, 0.01, 0.01};
    o.wps.world_frame = f;
  }
  o.has_odometry = odometry;
  o.odom_T_robot = world_T_robot;  // ground truth odometry
  return o;
}

inline lang::Program symmbot() {
  auto p = lang::load_program(std::string(WPCA_SOURCE_DIR) + "/examples/robots/symmbot.wp");
  if (!p) throw std::runtime_error(p.error().message);
  return *p;
}

inline BeliefStore symmbot_store(const std::string& robot = "r1") {
  auto s = BeliefStore::from_program(robot, symmbot());
  if (!s) throw std::runtime_error(s.error().message);
  return std::move(*s);
}

inline std::size_t count(const BeliefStore& s, BeliefType t) { return s.ids_of(t).size(); }

}  // namespace wpca::beliefs::test
