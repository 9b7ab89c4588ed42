#pragma once
// Which way is down (belief 2), from the best source a frame offers: a real
// recording's ground-truth poses or accelerometer, a mounted camera's robot
// frame, or the largest plane seen. docs/perception-output.md lists the
// priority.

#include <optional>
#include <string>

#include <Eigen/Geometry>

#include "wpca/perception/perception.hpp"
#include "wpca/perception/types.hpp"
#include "wpca/robot/frame.hpp"

namespace wpca::perception {

enum class GravitySource {
  Poses,          // world_T_robot (ground truth, world z up)
  Accelerometer,  // the camera's specific force (points up when still)
  Mount,          // a mounted camera: the robot frame's z is up by construction
  LargestPlane,   // after segmentation: the largest plane's normal is up
  Default,        // nothing known: the robot frame's -z, assumed
};

[[nodiscard]] const char* gravity_source_name(GravitySource s);  // "poses", "accelerometer", "mount", "largest_plane", "default"

// Which sources resolve_gravity may use; the mount and the default are always allowed.
struct GravityChoice {
  bool use_poses = true;
  bool use_accelerometer = true;
  bool largest_plane_is_floor = false;  // before the default: the largest plane is a floor or a table top
  // A mount that knows its own down (a tilted base); otherwise (0, 0, -1).
  std::optional<Eigen::Vector3d> mount_gravity_robot;
};

struct Gravity {
  Eigen::Vector3d down_robot = -Eigen::Vector3d::UnitZ();  // unit
  GravitySource source = GravitySource::Default;
  // Whether the robot frame's origin is on the floor (a real mount): then
  // the floor is the plane near z = 0; else the lowest big horizontal plane
  // (PerceptionConfig::floor_height_known).
  bool floor_height_known = false;
  // One sentence for a log: "gravity from the ground-truth poses"; the
  // default's says that it is assumed.
  [[nodiscard]] std::string describe() const;
};

// Priority: ground-truth poses, the accelerometer, the mount (when
// mount_gravity_robot is given or robot_T_camera is not the identity), the
// largest plane (when choice.largest_plane_is_floor; down_robot is then a
// placeholder until perceive() has planes), the default.
[[nodiscard]] Gravity resolve_gravity(const robot::DepthFrame& frame, const GravityChoice& choice = {});

// Perception with gravity: config.gravity and config.floor_height_known come
// from `gravity`. With GravitySource::LargestPlane the planes are segmented
// first, then down = -normal of the plane with the most support and the floor,
// lines, points and world frame are found with it; gravity.down_robot is
// updated to what was used (unchanged when no plane was found).
[[nodiscard]] WpSet perceive(const robot::DepthFrame& frame, const PerceptionConfig& config, Gravity& gravity);

// The largest plane's down (-normal; planes face the sensor, so a floor or a
// table top below it gives up); nullopt without planes.
[[nodiscard]] std::optional<Eigen::Vector3d> largest_plane_down(const WpSet& set);

}  // namespace wpca::perception
