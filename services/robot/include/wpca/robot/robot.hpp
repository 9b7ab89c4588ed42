#pragma once
// make_robot (issue 20 §3): the composition root of one robot. A RobotConfig
// says which of its services this process runs and how each is set up; the
// Robot owns them (over DDS, services/nodes) and stops them in order.
// `wpca run` runs every service of the simulated Symmbot, `wpca replay` a
// frame source, perception and the store, and each `wpca service NAME` one
// of them. With `embedded` set it is the whole robot in this process without
// DDS (services/embedded's SimRig), as the end-to-end tests and the bench use it.
//
// Order of start-up: perception, the simulated sensor, motion and the
// executor first (a DDS or DDS Security refusal stops there, before anything
// is written), then the store (`open_store`: the caller opens its files only
// now), its beliefs node and the fleet, and the frame source last, once the
// store listens.

#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "wpca/beliefs/persistence.hpp"
#include "wpca/beliefs/store.hpp"
#include "wpca/core/expected.hpp"
#include "wpca/embedded/sim_rig.hpp"
#include "wpca/executor/executor.hpp"
#include "wpca/nodes/beliefs_node.hpp"
#include "wpca/nodes/executor_node.hpp"
#include "wpca/nodes/fleet_node.hpp"
#include "wpca/nodes/motion_node.hpp"
#include "wpca/nodes/node_options.hpp"
#include "wpca/nodes/perception_node.hpp"
#include "wpca/nodes/sensor_node.hpp"
#include "wpca/nodes/sim_robot_spec.hpp"
#include "wpca/nodes/sim_sensor_node.hpp"
#include "wpca/perception/perception.hpp"
#include "wpca/sensor/source.hpp"

namespace wpca::robot {

// The belief store and its SQLite file (none: in memory only).
struct StoreParts {
  std::unique_ptr<beliefs::BeliefStore> store;
  std::unique_ptr<beliefs::BeliefDb> db;
};

// The whole simulated robot in this process without DDS (services/embedded):
// the reference the DDS robot is compared with, the end-to-end tests, the bench.
struct EmbeddedConfig {
  const lang::Program* program = nullptr;  // its innate beliefs; must outlive make_robot
  embedded::RigOptions rig;
};

struct RobotConfig {
  nodes::NodeOptions node;  // DDS domain and robot id

  // Set: the embedded robot and nothing else (every other field below is left unset).
  std::optional<EmbeddedConfig> embedded;

  // Frames from a recording or scripted simulated poses, in lockstep with the store.
  std::unique_ptr<sensor::FrameSource> frames;
  nodes::SensorOptions frame_options;
  std::function<void(const nodes::SensorProgress&)> on_frame_sent;

  // The simulated robot driven by the executor's actions: the Kinect renders
  // on take-data (sim_sensor), the Create drives (motion).
  std::optional<nodes::SimRobotSpec> sim_sensor;
  std::optional<nodes::SimRobotSpec> motion;

  std::optional<perception::PerceptionConfig> perception;
  std::function<void(const nodes::PerceptionProgress&)> on_percept;

  std::optional<nodes::ExecutorNodeOptions> executor;

  // The belief store, opened once the services above have started (empty: no store).
  std::function<Expected<StoreParts>()> open_store;
  std::function<void(const nodes::BeliefsProgress&)> on_revision;

  // A member of the fleet: the heartbeat, the peers, the store's belief set served to them (needs open_store).
  bool fleet = false;
  nodes::FleetOptions fleet_options;
  std::function<void(const nodes::FleetEvent&)> on_fleet_event;
};

// One robot's services in this process.
class Robot {
  struct Token {};  // only make_robot makes one

 public:
  explicit Robot(Token) {}
  Robot(const Robot&) = delete;
  Robot& operator=(const Robot&) = delete;
  // Stops the fleet first, then the executor, motion, the sensors, perception, the store.
  ~Robot();

  [[nodiscard]] const nodes::NodeOptions& node() const { return node_; }
  // Null for a service this robot does not run.
  [[nodiscard]] nodes::SensorNode* frames() const { return frames_.get(); }
  [[nodiscard]] nodes::SimSensorNode* sim_sensor() const { return sim_sensor_.get(); }
  [[nodiscard]] nodes::MotionNode* motion() const { return motion_.get(); }
  [[nodiscard]] nodes::PerceptionNode* perception() const { return perception_.get(); }
  [[nodiscard]] nodes::ExecutorNode* executor() const { return executor_.get(); }
  [[nodiscard]] nodes::BeliefsNode* beliefs() const { return beliefs_.get(); }
  [[nodiscard]] nodes::FleetNode* fleet() const { return fleet_.get(); }
  [[nodiscard]] embedded::SimRig* embedded() const { return rig_.get(); }
  // What the plan executor drives: the embedded rig, else the executor node's
  // ports over DDS; null when this robot runs neither.
  [[nodiscard]] executor::Ports* ports() const;
  // Stops every service but the store: what it holds no longer changes.
  void stop_inputs();
  // Stops everything now (as the destructor does): what the store holds is on disk after it.
  void stop();

 private:
  friend Expected<std::unique_ptr<Robot>> make_robot(RobotConfig config);

  nodes::NodeOptions node_;
  std::unique_ptr<nodes::PerceptionNode> perception_;
  std::unique_ptr<nodes::SimSensorNode> sim_sensor_;
  std::unique_ptr<nodes::MotionNode> motion_;
  std::unique_ptr<nodes::ExecutorNode> executor_;
  std::unique_ptr<nodes::BeliefsNode> beliefs_;
  std::unique_ptr<nodes::FleetNode> fleet_;
  std::unique_ptr<nodes::SensorNode> frames_;
  std::unique_ptr<embedded::SimRig> rig_;
};

// Starts the services `config` asks for, in the order above; the first that
// cannot start is the Error (the ones started before it are stopped), with
// the message of that service or of open_store. An embedded config with any
// other service is refused (ErrorCode::Invalid).
[[nodiscard]] Expected<std::unique_ptr<Robot>> make_robot(RobotConfig config);

// The fleet member a tool that is no robot is authenticated as (DDS
// Security): `wpca fleet init` issues its certificate.
[[nodiscard]] std::string tools_member();

}  // namespace wpca::robot
