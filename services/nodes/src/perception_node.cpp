// Perception over DDS: wpca/depth_frames in, wpca/wp_sets out (thesis
// Algorithm 3 via the perception library). A frame that fails validation is
// refused with a log line; nothing is published for it.
#include <atomic>
#include <thread>

#include "common.hpp"
#include "convert.hpp"
#include "wpca/beliefs/observe.hpp"
#include "wpca/nodes/perception_node.hpp"

namespace wpca::nodes {

struct PerceptionNode::Impl {
  std::unique_ptr<dds::Participant> participant;
  std::unique_ptr<Announcer> announcer;
  LostSampleLogger lost{dds::kDepthFrames.name};
  eprosima::fastdds::dds::DataReader* frames = nullptr;
  eprosima::fastdds::dds::DataWriter* wp_sets = nullptr;
  perception::PerceptionConfig config;
  std::string robot;
  std::function<void(const PerceptionProgress&)> on_frame;
  std::atomic<bool> stop{false};
  std::thread worker;

  void handle(const msg::DepthFrame& wire) {
    PerceptionProgress progress;
    progress.seq = wire.seq();
    if (wire.robot().to_string() != robot) return;  // another robot's sensor on this domain
    auto received = from_wire(wire);
    if (!received) {
      progress.rejected = received.error().message;
      spdlog::warn("perception: rejected depth frame seq {}: {}", wire.seq(), received.error().message);
      if (on_frame) on_frame(progress);
      return;
    }
    const robot::DepthFrame* frame = &received->frame;
    const wp::WpSet set = perception::perceive(*frame, config);
    // The WP set goes on with the frame's odometry (what the belief store places it with), never its truth.
    const beliefs::Observation observation = beliefs::observe(robot, wire.seq(), set, *frame, received->odom_T_robot);
    msg::WpSet out = to_wire(observation, wire.stamp_s());
    wp_sets->write(&out);
    progress.planes = set.planes.size();
    progress.lines = set.lines.size();
    progress.points = set.points.size();
    progress.world_frame = set.world_frame.has_value();
    if (on_frame) on_frame(progress);
  }

  void run() {
    while (!stop) take_all<msg::DepthFrame>(frames, [&](const msg::DepthFrame& f) { handle(f); });
  }
};

PerceptionNode::PerceptionNode(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

PerceptionNode::~PerceptionNode() {
  impl_->stop = true;
  if (impl_->worker.joinable()) impl_->worker.join();
  impl_->announcer.reset();
  impl_->participant.reset();
}

Expected<std::unique_ptr<PerceptionNode>> PerceptionNode::start(const NodeOptions& options, const perception::PerceptionConfig& config,
                                                                std::function<void(const PerceptionProgress&)> on_frame) {
  auto impl = std::make_unique<Impl>();
  auto participant = dds::Participant::create(options.domain_id, "wpca-perception", {options.robot_id});
  if (!participant) return participant.error();
  impl->participant = std::move(*participant);
  impl->config = config;
  impl->robot = options.robot_id;
  impl->on_frame = std::move(on_frame);
  impl->announcer = std::make_unique<Announcer>(*impl->participant, options.robot_id, "perception");
  auto w = impl->participant->writer<msg::WpSetPubSubType>(dds::kWpSets);
  if (!w) return w.error();
  impl->wp_sets = *w;
  auto r = impl->participant->reader<msg::DepthFramePubSubType>(dds::kDepthFrames, &impl->lost);
  if (!r) return r.error();
  impl->frames = *r;
  Impl* raw = impl.get();
  impl->worker = std::thread([raw] { raw->run(); });
  raw->announcer->state(msg::SERVICE_RUNNING);
  return std::unique_ptr<PerceptionNode>(new PerceptionNode(std::move(impl)));
}

}  // namespace wpca::nodes
