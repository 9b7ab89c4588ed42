// The simulated robot over DDS (DESIGN.md §3, §6): the Kinect renders on the
// executor's ACTION_TAKE_DATA, the Create moves on ACTION_ROTATE and
// ACTION_TRANSLATE. Both follow the same SimRobotSpec; the sensor learns
// where the robot truly is from the motion node's ActionResults.
#include <fmt/format.h>

#include <map>
#include <mutex>

#include "common.hpp"
#include "convert.hpp"
#include "wpca/nodes/nodes.hpp"
#include "wpca/robot/sim/drive.hpp"
#include "wpca/robot/sim/kinect.hpp"
#include "wpca/robot/sim/world.hpp"

namespace wpca::nodes {

namespace {
bool is_motion(msg::ActionKind k) { return k == msg::ACTION_ROTATE || k == msg::ACTION_TRANSLATE; }

std::array<double, 9> covariance_to_wire(const Eigen::Matrix3d& c) {
  std::array<double, 9> out{};
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 3; ++k) out[static_cast<std::size_t>(r * 3 + k)] = c(r, k);
  return out;
}
}  // namespace

// --- the simulated Kinect ---------------------------------------------------------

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
      poses[r.seq()] = {*truth, *odom, 0.0};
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
    robot::DepthFrame frame = kinect->render(it->second.truth, spec.seed * 1000003 + a.seq(), 0.0);
    msg::DepthFrame wire = to_wire(frame, robot, a.seq());
    // The frame carries the odometry (what the robot believes), not the truth.
    wire.has_odometry(true);
    wire.odom_T_robot(to_wire(it->second.odometry));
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
  impl->poses[0] = {start.isometry(), spec.odometry ? spec.odometry->isometry() : Eigen::Isometry3d::Identity(), 0.0};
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

// --- motion -------------------------------------------------------------------------

struct MotionNode::Impl {
  std::unique_ptr<dds::Participant> participant;
  std::unique_ptr<Announcer> announcer;
  eprosima::fastdds::dds::DataReader* actions = nullptr;
  eprosima::fastdds::dds::DataWriter* results = nullptr;
  std::unique_ptr<robot::sim::World> world;
  std::unique_ptr<motion::MotionService> service;
  const robot::sim::DifferentialDrive* drive = nullptr;
  std::string robot;
  mutable std::mutex mutex;  // the service: moved by the worker, read by drive_state()
  std::uint64_t done = 0;    // the last seq executed
  msg::ActionResult last;
  std::atomic<bool> stop{false};
  std::thread worker;

  msg::ActionResult result_of(const msg::Action& a) {
    msg::ActionResult r;
    r.robot(robot);
    r.seq(a.seq());
    const bool rotate = a.kind() == msg::ACTION_ROTATE;
    const motion::Control control{rotate ? motion::Control::Kind::Rotate : motion::Control::Kind::Translate,
                                  rotate ? a.rotate_rad() : a.translate_m()};
    std::scoped_lock lock(mutex);
    auto outcome = service->execute(control);
    if (!outcome) {
      r.ok(false);
      r.message(outcome.error().message.substr(0, 255));
      spdlog::warn("motion: rejected action seq {}: {}", a.seq(), outcome.error().message);
    } else {
      r.ok(true);
      r.bumped(outcome->report.bumped);
      r.executed(rotate ? outcome->report.executed * M_PI / 180.0 : outcome->report.executed);
      if (outcome->report.bumped) r.message("bumped");
    }
    r.odom_T_robot(to_wire(service->odometry().isometry()));
    r.covariance(covariance_to_wire(service->odometry().covariance));
    r.has_truth(service->base().has_truth());
    r.truth_T_robot(to_wire(service->base().truth()));
    return r;
  }

  void run() {
    while (!stop) {
      take_all<msg::Action>(actions, [&](const msg::Action& a) {
        if (a.robot().to_string() != robot || !is_motion(a.kind())) return;
        if (a.seq() < done) return;
        if (a.seq() == done) {  // a resend: the same result, no second motion
          results->write(&last);
          return;
        }
        last = result_of(a);
        done = a.seq();
        results->write(&last);
      });
    }
  }
};

MotionNode::MotionNode(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

MotionNode::~MotionNode() {
  impl_->stop = true;
  if (impl_->worker.joinable()) impl_->worker.join();
  impl_->announcer.reset();
  impl_->participant.reset();
}

Expected<std::unique_ptr<MotionNode>> MotionNode::start(const NodeOptions& options, const SimRobotSpec& spec, const motion::MotionConfig& config) {
  auto impl = std::make_unique<Impl>();
  auto world = robot::sim::World::load(spec.world_path, spec.world_name);
  if (!world) return world.error();
  impl->world = std::make_unique<robot::sim::World>(std::move(*world));
  const robot::sim::Pose2 start = spec.drive ? spec.drive->pose : spec.start;
  if (auto ok = robot::sim::check_start(*impl->world, start, config.model.robot_radius_m); !ok) return ok.error();
  auto drive = std::make_unique<robot::sim::DifferentialDrive>(impl->world.get(), spec.start, spec.seed, config.model);
  if (spec.drive) drive->restore(*spec.drive);
  impl->drive = drive.get();
  impl->service = std::make_unique<motion::MotionService>(std::make_unique<motion::SimBase>(std::move(drive)), config);
  if (spec.odometry) impl->service->set_odometry(*spec.odometry);
  impl->robot = options.robot_id;
  auto participant = dds::Participant::create(options.domain_id, "wpca-motion", {options.robot_id});
  if (!participant) return participant.error();
  impl->participant = std::move(*participant);
  impl->announcer = std::make_unique<Announcer>(*impl->participant, options.robot_id, "motion");
  auto a = impl->participant->reader<msg::ActionPubSubType>(dds::kActions);
  auto r = impl->participant->writer<msg::ActionResultPubSubType>(dds::kActionResults);
  if (!a) return a.error();
  if (!r) return r.error();
  impl->actions = *a;
  impl->results = *r;
  Impl* raw = impl.get();
  impl->worker = std::thread([raw] { raw->run(); });
  raw->announcer->state(msg::SERVICE_RUNNING, fmt::format("simulated iRobot Create in world '{}'", raw->world->name()));
  return std::unique_ptr<MotionNode>(new MotionNode(std::move(impl)));
}

robot::sim::DriveState MotionNode::drive_state() const {
  std::scoped_lock lock(impl_->mutex);
  return impl_->drive->state();
}

motion::PoseEstimate MotionNode::odometry() const {
  std::scoped_lock lock(impl_->mutex);
  return impl_->service->odometry();
}

}  // namespace wpca::nodes
