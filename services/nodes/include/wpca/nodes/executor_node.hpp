#pragma once
// The executor's end of the DDS cycle (DESIGN.md §3): executor::Ports over
// the wire, for the plan executor in this process. No DDS type appears here.

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "wpca/core/expected.hpp"
#include "wpca/executor/executor.hpp"
#include "wpca/nodes/node_options.hpp"

namespace wpca::nodes {

struct ExecutorNodeOptions {
  // Lockstep: without the cycle's results in this time the action is sent
  // again (a restarted service picks it up) ...
  std::chrono::milliseconds ack_timeout{5000};
  // ... and the services the cycle waits for are checked: one that stopped or
  // fell silent (ServiceAnnouncement heartbeats) is named, and the run stops
  // (or, with wait_for_lost_services, waits for it to come back).
  std::chrono::milliseconds liveness_timeout{3000};
  bool wait_for_lost_services = false;
  // How long to wait at the start for the services of the robot.
  std::chrono::milliseconds discovery_timeout{15000};
  // A simulator's true start pose, when the caller knows it (the embedded
  // run): the truth of frames taken before the first motion.
  std::optional<Eigen::Isometry3d> start_truth;
};

// executor::Ports over wpca/actions out and wpca/belief_updates,
// wpca/beliefs (a mirror of the store), wpca/wp_sets and
// wpca/action_results in; wpca/plan_status out.
class ExecutorNode {
 public:
  [[nodiscard]] static Expected<std::unique_ptr<ExecutorNode>> start(const NodeOptions& options, const ExecutorNodeOptions& executor = {});
  ~ExecutorNode();
  ExecutorNode(const ExecutorNode&) = delete;
  ExecutorNode& operator=(const ExecutorNode&) = delete;
  // Waits until the belief store has announced itself and the mirror holds
  // its beliefs; returns the last cycle it acknowledged (0: a fresh store).
  [[nodiscard]] Expected<std::uint64_t> wait_for_store();
  [[nodiscard]] executor::Ports& ports();
  void publish_status(const executor::CycleReport& report, bool done, const std::string& message);
  // Per cycle, from the action results: the odometry and, in a simulator, the truth.
  struct Stamped {
    std::uint64_t seq = 0;
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  };
  [[nodiscard]] const std::vector<Stamped>& odometry() const;
  [[nodiscard]] const std::vector<Stamped>& truth() const;
  // The truth at the last frame taken (a simulator; identity otherwise).
  [[nodiscard]] bool truth_at_last_frame(Eigen::Isometry3d& world_T_robot) const;
  struct Impl;

 private:
  explicit ExecutorNode(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace wpca::nodes
