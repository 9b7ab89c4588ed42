#pragma once
// The beliefs stage's input from one depth frame (thesis §3.6.4): the WP set
// perception found in it, placed by the frame's odometry (Algorithm 9's pose;
// never its ground truth), with the frame's RGB and camera when the set holds
// the world frame (belief 11, §3.6.5, §5.5.1). The embedded run and the DDS
// adapters both build their Observation here, so the two cannot differ.

#include <cstdint>
#include <optional>
#include <string>

#include <Eigen/Geometry>

#include "wpca/beliefs/store.hpp"
#include "wpca/core/wp_set.hpp"
#include "wpca/robot/frame.hpp"

namespace wpca::beliefs {

// odom_T_robot: the frame's odometry, if it has one (recordings without
// odometry: none, and the store revises in that moment's robot frame).
[[nodiscard]] Observation observe(std::string robot_id, std::uint64_t seq, wp::WpSet wps, const robot::DepthFrame& frame,
                                  const std::optional<Eigen::Isometry3d>& odom_T_robot);

}  // namespace wpca::beliefs
