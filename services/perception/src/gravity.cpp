// Which way is down, per frame (gravity.hpp).
#include "wpca/perception/gravity.hpp"

namespace wpca::perception {

namespace {
// A real mount (the Kinect's 0.82 m up and pitched) puts the robot frame's
// origin on the floor; the identity is a recording whose robot is its camera.
bool is_mounted(const robot::DepthFrame& frame) { return !frame.robot_T_camera.isApprox(Eigen::Isometry3d::Identity(), 1e-12); }
}  // namespace

const char* gravity_source_name(GravitySource s) {
  switch (s) {
    case GravitySource::Poses: return "poses";
    case GravitySource::Accelerometer: return "accelerometer";
    case GravitySource::Mount: return "mount";
    case GravitySource::LargestPlane: return "largest_plane";
    case GravitySource::Default: return "default";
  }
  return "?";
}

std::string Gravity::describe() const {
  switch (source) {
    case GravitySource::Poses: return "gravity from the ground-truth poses";
    case GravitySource::Accelerometer: return "gravity from the accelerometer";
    case GravitySource::Mount: return "gravity from the camera mount (the robot frame's z is up)";
    case GravitySource::LargestPlane: return "gravity from the largest plane (assumed to be a floor or a table top)";
    case GravitySource::Default:
      return "warning: gravity is assumed to be the robot frame's -z (no ground-truth poses, accelerometer or camera mount)";
  }
  return "?";
}

Gravity resolve_gravity(const robot::DepthFrame& frame, const GravityChoice& choice) {
  Gravity g;
  g.floor_height_known = is_mounted(frame);
  if (choice.use_poses && frame.has_true_pose) {
    // The recording's world has z up (TUM, the simulator): world down into the robot frame.
    g.down_robot = frame.world_T_robot.linear().transpose() * Eigen::Vector3d(0, 0, -1);
    g.source = GravitySource::Poses;
  } else if (choice.use_accelerometer && frame.accelerometer_camera_mps2 && frame.accelerometer_camera_mps2->norm() > 1e-6) {
    // Specific force points up when still: down is its opposite.
    g.down_robot = -(frame.robot_T_camera.linear() * *frame.accelerometer_camera_mps2).normalized();
    g.source = GravitySource::Accelerometer;
  } else if (choice.mount_gravity_robot && choice.mount_gravity_robot->norm() > 1e-9) {
    g.down_robot = choice.mount_gravity_robot->normalized();
    g.source = GravitySource::Mount;
  } else if (is_mounted(frame)) {
    g.down_robot = Eigen::Vector3d(0, 0, -1);  // the robot frame's z is up by construction
    g.source = GravitySource::Mount;
  } else if (choice.largest_plane_is_floor) {
    g.down_robot = Eigen::Vector3d(0, 0, -1);  // a placeholder: perceive(frame, config, gravity) sets it
    g.source = GravitySource::LargestPlane;
    g.floor_height_known = false;
  } else {
    g.down_robot = Eigen::Vector3d(0, 0, -1);
    g.source = GravitySource::Default;
  }
  g.down_robot.normalize();
  return g;
}

}  // namespace wpca::perception
