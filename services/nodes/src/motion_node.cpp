// The simulated Create over DDS (DESIGN.md §3, §6): it moves on
// ACTION_ROTATE and ACTION_TRANSLATE through motion::act (the stage SimRig
// calls too) and answers each with an ActionResult: executed_rad or
// executed_m, the odometry and its covariance, the simulator's truth.
#include <fmt/format.h>

#include <mutex>

#include "common.hpp"
#include "convert.hpp"
#include "wpca/nodes/motion_node.hpp"
#include "wpca/robot/sim/drive.hpp"
#include "wpca/robot/sim/world.hpp"

namespace wpca::nodes {

namespace {
bool is_motion(msg::ActionKind k) { return k == msg::ACTION_ROTATE || k == msg::ACTION_TRANSLATE; }
}  // namespace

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
    auto acted = motion::act(*service, control);
    if (!acted) {
      r.ok(false);
      r.message(acted.error().message.substr(0, 255));
      spdlog::warn("motion: rejected action seq {}: {}", a.seq(), acted.error().message);
    } else {
      r.ok(true);
      r.bumped(acted->bumped);
      r.executed_rad(acted->executed_rad);
      r.executed_m(acted->executed_m);
      if (acted->bumped) r.message("bumped");
    }
    r.odom_T_robot(to_wire(service->odometry().isometry()));
    r.covariance_m_rad(covariance_to_wire(service->odometry().covariance));
    r.has_truth(service->base().has_truth());
    r.truth_T_robot(to_wire(service->base().truth()));
    r.stamp_s(drive->time_s());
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
