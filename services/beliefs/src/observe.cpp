#include "wpca/beliefs/observe.hpp"

#include <utility>

namespace wpca::beliefs {

Observation observe(std::string robot_id, std::uint64_t seq, wp::WpSet wps, const robot::DepthFrame& frame,
                    const std::optional<Eigen::Isometry3d>& odom_T_robot) {
  Observation o;
  o.robot_id = std::move(robot_id);
  o.seq = seq;
  o.has_odometry = odom_T_robot.has_value();
  o.odom_T_robot = odom_T_robot.value_or(Eigen::Isometry3d::Identity());
  if (wps.world_frame && !frame.rgb.empty()) {  // the world frame image, belief 11
    o.rgb_width = frame.camera.width;
    o.rgb_height = frame.camera.height;
    o.rgb = frame.rgb;
    // The camera, so that another robot can find the corner in it (§5.5.1).
    o.rgb_fx = frame.camera.fx;
    o.rgb_fy = frame.camera.fy;
    o.rgb_cx = frame.camera.cx;
    o.rgb_cy = frame.camera.cy;
    o.robot_T_camera = frame.robot_T_camera;
  }
  o.wps = std::move(wps);
  return o;
}

}  // namespace wpca::beliefs
