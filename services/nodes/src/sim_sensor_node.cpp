// The simulated Kinect over DDS (DESIGN.md §3, §6): it renders on the
// executor's ACTION_TAKE_DATA (sensor::sense, the stage SimRig calls too), at
// the true pose the motion node's ActionResults report, and sends the frame
// with the odometry and, apart, that truth.
#include <fmt/format.h>

#include <map>

#include "common.hpp"
#include "convert.hpp"
#include "wpca/nodes/sim_sensor_node.hpp"
#include "wpca/robot/sim/kinect.hpp"
#include "wpca/robot/sim/world.hpp"
#include "wpca/sensor/source.hpp"

namespace wpca::nodes {

struct SimSensorNode::Impl {
  std::unique_ptr<dds::Participant> participant;
  std::unique_ptr<Announcer> announcer;
  eprosima::fastdds::dds::DataReader *actions = nullptr, *results = nullptr;
  eprosima::fastdds::dds::DataWriter* frames = nullptr;
  std::unique_ptr<robot::sim::World> world;
  std::unique_ptr<robot::sim::KinectSimulator> kinect;
  SimRobotSpec spec;
  std::string robot;
  // Where each motion left the robot: truth and odometry, by the action's seq.
  struct Pose {
    Eigen::Isometry3d truth, odometry;
    double stamp_s = 0;
  };
  std::map<std::uint64_t, Pose> poses;  // 0: the start
  std::optional<msg::Action> waiting;   // a TAKE_DATA whose pose has not arrived yet
  std::uint64_t rendered = 0;
  msg::DepthFrame last;
  std::atomic<bool> stop{false};
  std::thread worker;

  void read_results() {
    take_all<msg::ActionResult>(results, [&](const msg::ActionResult& r) {
      if (r.robot().to_string() != robot || !r.has_truth()) return;
      auto truth = pose_from_wire(r.truth_T_robot(), "truth_T_robot");
      auto odom = pose_from_wire(r.odom_T_robot(), "odom_T_robot");
      if (!truth || !odom) {
        spdlog::warn("sensor: rejected action result seq {}: {}", r.seq(), !truth ? truth.error().message : odom.error().message);
        return;
      }
      poses[r.seq()] = {*truth, *odom, r.stamp_s()};
    }, std::chrono::milliseconds(0));
  }

  // Renders `a` when the pose it names has arrived; false: still waiting.
  bool try_render(const msg::Action& a) {
    auto it = poses.find(a.pose_seq());
    if (it == poses.end()) return false;
    if (a.seq() == rendered) {  // a resend: the same frame again
      frames->write(&last);
      return true;
    }
    const robot::DepthFrame frame = sensor::sense(*kinect, it->second.truth, spec.seed, a.seq(), it->second.stamp_s);  // stamped as embedded::SimRig stamps it
    // The frame carries the odometry (what the robot believes) and, apart, the truth it was rendered from.
    msg::DepthFrame wire = to_wire(frame, robot, a.seq(), it->second.odometry);
    frames->write(&wire);
    last = std::move(wire);
    rendered = a.seq();
    return true;
  }

  void run() {
    DataWaiter waiter;
    waiter.attach(actions);
    waiter.attach(results);
    while (!stop) {
      waiter.wait(std::chrono::milliseconds(100));
      read_results();
      take_all<msg::Action>(actions, [&](const msg::Action& a) {
        if (a.robot().to_string() != robot || a.kind() != msg::ACTION_TAKE_DATA) return;
        if (a.seq() < rendered) return;  // an old action (transient-local history)
        waiting = a;
      }, std::chrono::milliseconds(0));
      if (waiting && try_render(*waiting)) waiting.reset();
    }
  }
};

SimSensorNode::SimSensorNode(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

SimSensorNode::~SimSensorNode() {
  impl_->stop = true;
  if (impl_->worker.joinable()) impl_->worker.join();
  impl_->announcer.reset();
  impl_->participant.reset();
}

Expected<std::unique_ptr<SimSensorNode>> SimSensorNode::start(const NodeOptions& options, const SimRobotSpec& spec) {
  auto impl = std::make_unique<Impl>();
  auto world = robot::sim::World::load(spec.world_path, spec.world_name);
  if (!world) return world.error();
  impl->world = std::make_unique<robot::sim::World>(std::move(*world));
  robot::sim::KinectNoise noise;
  noise.enabled = spec.noise;
  impl->kinect = std::make_unique<robot::sim::KinectSimulator>(*impl->world, robot::CameraIntrinsics::kinect_v2(), spec.robot_T_camera, noise);
  impl->spec = spec;
  impl->robot = options.robot_id;
  const robot::sim::Pose2 start = spec.drive ? spec.drive->pose : spec.start;
  impl->poses[0] = {start.isometry(), spec.odometry ? spec.odometry->isometry() : Eigen::Isometry3d::Identity(), spec.drive ? spec.drive->time_s : 0.0};
  auto participant = dds::Participant::create(options.domain_id, "wpca-sensor", {options.robot_id});
  if (!participant) return participant.error();
  impl->participant = std::move(*participant);
  impl->announcer = std::make_unique<Announcer>(*impl->participant, options.robot_id, "sensor");
  auto w = impl->participant->writer<msg::DepthFramePubSubType>(dds::kDepthFrames);
  auto a = impl->participant->reader<msg::ActionPubSubType>(dds::kActions);
  auto r = impl->participant->reader<msg::ActionResultPubSubType>(dds::kActionResults);
  if (!w) return w.error();
  if (!a) return a.error();
  if (!r) return r.error();
  impl->frames = *w;
  impl->actions = *a;
  impl->results = *r;
  Impl* raw = impl.get();
  impl->worker = std::thread([raw] { raw->run(); });
  raw->announcer->state(msg::SERVICE_RUNNING, fmt::format("simulated Kinect v2 in world '{}'", raw->world->name()));
  return std::unique_ptr<SimSensorNode>(new SimSensorNode(std::move(impl)));
}

}  // namespace wpca::nodes
