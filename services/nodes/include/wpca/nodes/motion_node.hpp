#pragma once
// Motion as a DDS service (thesis §3.6.8.1), the simulated Create driven by
// the executor's actions. No DDS type appears here.

#include <memory>

#include "wpca/core/expected.hpp"
#include "wpca/motion/motion.hpp"
#include "wpca/nodes/node_options.hpp"
#include "wpca/nodes/sim_robot_spec.hpp"
#include "wpca/robot/sim/drive.hpp"

namespace wpca::nodes {

// ACTION_ROTATE / ACTION_TRANSLATE executed once per seq on the simulated
// Create through motion::act, the stage SimRig calls too (compensated,
// Table 3.1 / Eq. 3.3), the result (executed_rad or executed_m, odometry by
// Algorithm 9, bump, ground truth) on wpca/action_results. A resent action
// gets the same result again.
class MotionNode {
 public:
  [[nodiscard]] static Expected<std::unique_ptr<MotionNode>> start(const NodeOptions& options, const SimRobotSpec& spec,
                                                                   const motion::MotionConfig& config = {});
  ~MotionNode();
  MotionNode(const MotionNode&) = delete;
  MotionNode& operator=(const MotionNode&) = delete;
  // For saving a run to resume: the drive and the odometry now.
  [[nodiscard]] robot::sim::DriveState drive_state() const;
  [[nodiscard]] motion::PoseEstimate odometry() const;
  struct Impl;

 private:
  explicit MotionNode(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace wpca::nodes
