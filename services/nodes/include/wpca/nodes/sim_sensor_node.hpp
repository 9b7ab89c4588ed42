#pragma once
// The simulated Kinect as a DDS service, driven by the executor's actions.
// No DDS type appears here.

#include <memory>

#include "wpca/core/expected.hpp"
#include "wpca/nodes/node_options.hpp"
#include "wpca/nodes/sim_robot_spec.hpp"

namespace wpca::nodes {

// On each ACTION_TAKE_DATA it renders the frame at the true pose the motion
// node reported for the action's pose_seq (waiting for that ActionResult)
// through sensor::sense, the stage SimRig calls too, and publishes it on
// wpca/depth_frames with the action's seq, that result's odometry
// (odom_T_robot) and, apart, the truth (truth_T_robot).
class SimSensorNode {
 public:
  [[nodiscard]] static Expected<std::unique_ptr<SimSensorNode>> start(const NodeOptions& options, const SimRobotSpec& spec);
  ~SimSensorNode();
  SimSensorNode(const SimSensorNode&) = delete;
  SimSensorNode& operator=(const SimSensorNode&) = delete;
  struct Impl;

 private:
  explicit SimSensorNode(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace wpca::nodes
