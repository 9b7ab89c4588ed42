// The sensor service over DDS: frames from a FrameSource (simulated Kinect or
// a recording) out on wpca/depth_frames, in lockstep with the belief store's
// acknowledgements on wpca/belief_updates (DESIGN.md §3).
#include <algorithm>

#include <fmt/format.h>

#include "common.hpp"
#include "convert.hpp"
#include "wpca/nodes/sensor_node.hpp"
#include "wpca/sensor/source.hpp"

namespace wpca::nodes {

struct SensorNode::Impl {
  std::unique_ptr<dds::Participant> participant;
  std::unique_ptr<Announcer> announcer;
  eprosima::fastdds::dds::DataWriter* frames = nullptr;
  eprosima::fastdds::dds::DataReader* updates = nullptr;
  std::unique_ptr<sensor::FrameSource> source;
  SensorOptions options;
  std::string robot;
  std::function<void(const SensorProgress&)> on_frame;
  std::uint64_t acked = 0;

  void read_acks(std::chrono::milliseconds wait) {
    take_all<msg::BeliefUpdate>(updates, [&](const msg::BeliefUpdate& u) {
      if (u.robot().to_string() == robot) acked = std::max<std::uint64_t>(acked, u.seq());
    }, wait);
  }
};

SensorNode::SensorNode(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

SensorNode::~SensorNode() {
  impl_->announcer.reset();
  impl_->participant.reset();
}

Expected<std::unique_ptr<SensorNode>> SensorNode::start(const NodeOptions& options, std::unique_ptr<sensor::FrameSource> source,
                                                        const SensorOptions& sensor_options, std::function<void(const SensorProgress&)> on_frame) {
  if (!source) return Error{ErrorCode::Invalid, "the sensor has no frame source"};
  auto impl = std::make_unique<Impl>();
  auto participant = dds::Participant::create(options.domain_id, "wpca-sensor", {options.robot_id});
  if (!participant) return participant.error();
  impl->participant = std::move(*participant);
  impl->source = std::move(source);
  impl->options = sensor_options;
  impl->robot = options.robot_id;
  impl->on_frame = std::move(on_frame);
  impl->announcer = std::make_unique<Announcer>(*impl->participant, options.robot_id, "sensor");
  auto w = impl->participant->writer<msg::DepthFramePubSubType>(dds::kDepthFrames);
  if (!w) return w.error();
  impl->frames = *w;
  auto r = impl->participant->reader<msg::BeliefUpdatePubSubType>(dds::kBeliefUpdates);
  if (!r) return r.error();
  impl->updates = *r;
  impl->announcer->state(msg::SERVICE_RUNNING, impl->source->describe());
  return std::unique_ptr<SensorNode>(new SensorNode(std::move(impl)));
}

Expected<std::size_t> SensorNode::wait_done(const std::function<bool()>& stop) {
  Impl& s = *impl_;
  auto stopped = [&] { return stop && stop(); };
  // A store that is already running tells us (transient-local) what it has:
  // frames it acknowledged are not sent again.
  if (dds::wait_matched(s.updates, 1, std::chrono::milliseconds(1500))) s.read_acks(std::chrono::milliseconds(300));
  std::size_t sent = 0;
  std::uint64_t seq = 0;
  const std::size_t total = s.source->size();
  while (!stopped()) {
    auto next = s.source->next();
    if (!next) return next.error();
    if (!next->has_value()) break;
    ++seq;
    if (seq <= s.acked) continue;
    // A frame source has no odometry of its own: where it knows the truth
    // (a simulator's pose, a recording's reference trajectory) that truth
    // stands in for the odometry (sensor/source.hpp), and travels as both.
    const robot::DepthFrame& frame = **next;
    msg::DepthFrame wire = to_wire(frame, s.robot, seq, frame.has_true_pose ? std::optional(frame.world_T_robot) : std::nullopt);
    SensorProgress progress{seq, static_cast<std::size_t>(seq - 1), total, 0};
    if (!s.frames->write(&wire)) return Error{ErrorCode::Io, fmt::format("could not publish depth frame seq {}", seq)};
    ++sent;
    if (s.on_frame) s.on_frame(progress);
    if (!s.options.lockstep) {
      std::this_thread::sleep_for(s.options.period);
      continue;
    }
    auto waited = std::chrono::milliseconds(0);
    while (s.acked < seq && !stopped()) {
      s.read_acks(std::chrono::milliseconds(100));
      waited += std::chrono::milliseconds(100);
      if (s.acked >= seq || waited < s.options.ack_timeout) continue;
      if (++progress.resends > s.options.max_resends)
        return Error{ErrorCode::Io, fmt::format("no belief store acknowledged frame seq {} after {} resends", seq, s.options.max_resends)};
      spdlog::warn("sensor: frame seq {} not acknowledged within {} ms, sending it again", seq, s.options.ack_timeout.count());
      s.frames->write(&wire);
      waited = std::chrono::milliseconds(0);
    }
  }
  if (stopped()) return Error{ErrorCode::Io, fmt::format("stopped after {} frames", sent)};
  return sent;
}

}  // namespace wpca::nodes
