#pragma once
// One simulated Symmbot (DESIGN.md §6) as the simulated sensor and the
// motion node of services/nodes share it: the world, where it starts, its seed.

#include <cstdint>
#include <optional>
#include <string>

#include <Eigen/Geometry>

#include "wpca/motion/motion.hpp"
#include "wpca/robot/frame.hpp"
#include "wpca/robot/sim/drive.hpp"

namespace wpca::nodes {

// The sensor and the motion node of one robot get the same spec.
struct SimRobotSpec {
  std::string world_path;  // a .wp file with a world
  std::string world_name;  // which world of it; empty: the first
  Eigen::Isometry3d robot_T_camera = robot::kinect_mount();  // belief 6 of the robot file
  robot::sim::Pose2 start;
  std::uint64_t seed = 1;  // the drive's noise; frame k is rendered with sensor::frame_seed(seed, k) (as embedded::SimRig)
  bool noise = true;
  // Resuming a run: where the drive was and what its odometry said.
  std::optional<robot::sim::DriveState> drive;
  std::optional<motion::PoseEstimate> odometry;
};

}  // namespace wpca::nodes
