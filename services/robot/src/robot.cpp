#include "wpca/robot/robot.hpp"

#include "wpca/dds/participant.hpp"

namespace wpca::robot {

Robot::~Robot() { stop(); }

void Robot::stop_inputs() {
  fleet_.reset();
  frames_.reset();
  executor_.reset();
  motion_.reset();
  sim_sensor_.reset();
  perception_.reset();
}

void Robot::stop() {
  stop_inputs();
  beliefs_.reset();
  rig_.reset();
}

executor::Ports* Robot::ports() const {
  if (rig_) return rig_.get();
  return executor_ ? &executor_->ports() : nullptr;
}

Expected<std::unique_ptr<Robot>> make_robot(RobotConfig config) {
  auto robot = std::make_unique<Robot>(Robot::Token{});
  robot->node_ = config.node;
  const nodes::NodeOptions& node = config.node;
  if (config.embedded) {
    const bool others = config.frames || config.sim_sensor || config.motion || config.perception || config.executor || config.open_store || config.fleet;
    if (others || !config.embedded->program)
      return Error{ErrorCode::Invalid, "make_robot: an embedded robot needs its program and runs no other service in the process"};
    auto rig = embedded::SimRig::create(*config.embedded->program, config.embedded->rig);
    if (!rig) return rig.error();
    robot->rig_ = std::move(*rig);
    return robot;
  }
  if (config.perception) {
    auto n = nodes::PerceptionNode::start(node, *config.perception, std::move(config.on_percept));
    if (!n) return n.error();
    robot->perception_ = std::move(*n);
  }
  if (config.sim_sensor) {
    auto n = nodes::SimSensorNode::start(node, *config.sim_sensor);
    if (!n) return n.error();
    robot->sim_sensor_ = std::move(*n);
  }
  if (config.motion) {
    auto n = nodes::MotionNode::start(node, *config.motion);
    if (!n) return n.error();
    robot->motion_ = std::move(*n);
  }
  if (config.executor) {
    auto n = nodes::ExecutorNode::start(node, *config.executor);
    if (!n) return n.error();
    robot->executor_ = std::move(*n);
  }
  if (config.open_store) {
    auto parts = config.open_store();
    if (!parts) return parts.error();
    auto n = nodes::BeliefsNode::start(node, std::move(parts->store), std::move(parts->db), std::move(config.on_revision));
    if (!n) return n.error();
    robot->beliefs_ = std::move(*n);
  }
  if (config.fleet) {
    nodes::FleetNode::Provider serve;
    if (auto* store = robot->beliefs_.get()) serve = [store](const std::string& query) { return store->belief_set(query); };
    auto n = nodes::FleetNode::start(node, config.fleet_options, std::move(serve), std::move(config.on_fleet_event));
    if (!n) return n.error();
    robot->fleet_ = std::move(*n);
  }
  if (config.frames) {
    auto n = nodes::SensorNode::start(node, std::move(config.frames), config.frame_options, std::move(config.on_frame_sent));
    if (!n) return n.error();
    robot->frames_ = std::move(*n);
  }
  return robot;
}

std::string tools_member() { return dds::kClientMember; }

}  // namespace wpca::robot
