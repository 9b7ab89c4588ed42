// The executor's end of the DDS cycle (DESIGN.md §3): one Action per cycle
// out; the cycle is over when the belief store has acknowledged it (and,
// for take data, perception's WP set and, for a motion, the motion node's
// result have arrived) and the mirror of the store reflects every change the
// acknowledgement lists. Services the cycle waits for are watched through
// their heartbeats: one that is gone is named.
#include <fmt/format.h>

#include <map>

#include "common.hpp"
#include "convert.hpp"
#include "wpca/nodes/executor_node.hpp"

namespace wpca::nodes {

namespace {
msg::ActionKind wire_kind(const executor::Command& c) {
  using K = executor::Command::Kind;
  switch (c.kind) {
    case K::TakeData: return msg::ACTION_TAKE_DATA;
    case K::Rotate: return msg::ACTION_ROTATE;
    case K::Translate: return msg::ACTION_TRANSLATE;
    case K::Store: break;
  }
  switch (c.store) {
    case beliefs::StoreCommand::Nothing: return msg::ACTION_NOTHING;
    case beliefs::StoreCommand::ForgetNonFloor: return msg::ACTION_FORGET_NON_FLOOR;
    case beliefs::StoreCommand::FindFloor: return msg::ACTION_FIND_FLOOR;
    case beliefs::StoreCommand::AdoptWorldFrame: return msg::ACTION_ADOPT_WORLD_FRAME;
    case beliefs::StoreCommand::SetPlanDone: return msg::ACTION_SET_PLAN_DONE;
    case beliefs::StoreCommand::CombineWps: return msg::ACTION_COMBINE_WPS;
    case beliefs::StoreCommand::ExtendWps: return msg::ACTION_EXTEND_WPS;
    case beliefs::StoreCommand::Terminate: return msg::ACTION_TERMINATE;
  }
  return msg::ACTION_NOTHING;
}

using Clock = std::chrono::steady_clock;
}  // namespace

struct ExecutorNode::Impl final : executor::Ports {
  std::unique_ptr<dds::Participant> participant;
  std::unique_ptr<Announcer> announcer;
  std::unique_ptr<ServiceWatch> watch;
  eprosima::fastdds::dds::DataWriter *actions = nullptr, *status = nullptr;
  eprosima::fastdds::dds::DataReader *updates = nullptr, *beliefs_in = nullptr, *wp_sets = nullptr, *results = nullptr;
  DataWaiter waiter;
  LostSampleLogger lost_beliefs{dds::kBeliefs.name}, lost_wp_sets{dds::kWpSets.name};
  std::string robot;
  ExecutorNodeOptions options;
  executor::BeliefView view;
  bool has_update = false;
  msg::BeliefUpdate last_update;
  std::map<std::uint64_t, wp::WpSet> percepts;
  std::map<std::uint64_t, sharing::CornerImage> corner_images;  // by seq: the world frame candidates' images
  std::map<std::uint64_t, msg::ActionResult> motion_results;
  std::uint64_t last_motion_seq = 0;
  std::vector<Stamped> odometry, truth;
  bool has_frame_truth = false;
  Eigen::Isometry3d frame_truth = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d current_truth = Eigen::Isometry3d::Identity();
  bool has_truth = false;

  void poll() {
    watch->poll();
    take_all<msg::BeliefUpdate>(updates, [&](const msg::BeliefUpdate& u) {
      if (u.robot().to_string() != robot) return;
      if (!has_update || u.seq() >= last_update.seq()) last_update = u, has_update = true;
    }, std::chrono::milliseconds(0));
    // Beliefs, and tombstones of removed ones (Belief.removed).
    msg::Belief sample;
    eprosima::fastdds::dds::SampleInfo info;
    while (beliefs_in->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK) {
      if (info.valid_data) {
        if (sample.robot().to_string() != robot) continue;
        if (sample.removed()) {
          view.erase(sample.id());
          continue;
        }
        auto b = from_wire(sample);
        if (!b) {
          spdlog::warn("executor: rejected belief {}: {}", sample.id(), b.error().message);
          continue;
        }
        view.upsert(std::move(*b));
      }
    }
    take_all<msg::WpSet>(wp_sets, [&](const msg::WpSet& w) {
      if (w.robot().to_string() != robot) return;
      auto set = from_wire(w);
      if (!set) {
        spdlog::warn("executor: rejected wp set seq {}: {}", w.seq(), set.error().message);
        return;
      }
      for (auto& p : set->planes) p.pixels.clear();
      // The candidate's image and camera, for world-frame matching (§5.5.1).
      corner_images.erase(w.seq());
      if (set->world_frame && !w.world_frame_rgb().empty() && w.world_frame_camera_px()[0] != 0.0) {
        auto mount = pose_from_wire(w.world_frame_robot_T_camera(), "world_frame_robot_T_camera");
        const std::size_t pixels = static_cast<std::size_t>(w.world_frame_rgb_width()) * w.world_frame_rgb_height();
        if (!mount || w.world_frame_rgb().size() != 3 * pixels) {
          spdlog::warn("executor: wp set seq {}: world frame image unusable: {}", w.seq(),
                       !mount ? mount.error().message : fmt::format("{} bytes for {} pixels", w.world_frame_rgb().size(), pixels));
        } else {
          sharing::CornerImage image;
          image.width = w.world_frame_rgb_width();
          image.height = w.world_frame_rgb_height();
          image.rgb = w.world_frame_rgb();
          image.fx = w.world_frame_camera_px()[0];
          image.fy = w.world_frame_camera_px()[1];
          image.cx = w.world_frame_camera_px()[2];
          image.cy = w.world_frame_camera_px()[3];
          image.camera_T_world = mount->inverse() * set->world_frame->robot_T_world;
          corner_images[w.seq()] = std::move(image);
        }
      }
      percepts[w.seq()] = std::move(*set);
      while (percepts.size() > 4) percepts.erase(percepts.begin());
      while (corner_images.size() > 4) corner_images.erase(corner_images.begin());
    }, std::chrono::milliseconds(0));
    take_all<msg::ActionResult>(results, [&](const msg::ActionResult& r) {
      if (r.robot().to_string() != robot) return;
      motion_results[r.seq()] = r;
      while (motion_results.size() > 4) motion_results.erase(motion_results.begin());
    }, std::chrono::milliseconds(0));
  }

  // Whether the mirror shows every change the acknowledgement of `seq` lists
  // (`missing`: the first that it does not show).
  bool mirror_has(const msg::BeliefUpdate& u, std::string* missing = nullptr) const {
    for (const auto& c : u.changes()) {
      const auto* b = view.find(static_cast<beliefs::BeliefId>(c.id()));
      const bool removed = c.kind() == msg::CHANGE_REMOVED;
      if (removed ? b == nullptr : b != nullptr && b->revision >= c.revision()) continue;
      if (missing)
        *missing = removed ? fmt::format("belief {} is still there after its removal", c.id())
                           : fmt::format("belief {} revision {} (have {})", c.id(), c.revision(), b ? static_cast<long>(b->revision) : -1L);
      return false;
    }
    return true;
  }

  Expected<executor::CycleResult> run(std::uint64_t seq, const executor::Command& command) override {
    using K = executor::Command::Kind;
    msg::Action a;
    a.robot(robot);
    a.seq(seq);
    a.kind(wire_kind(command));
    if (command.kind == K::Rotate) a.rotate_rad(command.value);
    if (command.kind == K::Translate) a.translate_m(command.value);
    a.pose_seq(last_motion_seq);
    const bool motion = command.kind == K::Rotate || command.kind == K::Translate;
    std::vector<std::string> needed{"beliefs"};
    if (command.kind == K::TakeData) needed = {"sensor", "perception", "beliefs"};
    if (motion) needed = {"motion", "beliefs"};
    if (!actions->write(&a)) return Error{ErrorCode::Io, fmt::format("could not publish action {}", seq)};
    const auto started = Clock::now();
    auto sent = started;
    std::set<std::string> reported;
    for (;;) {
      waiter.wait(std::chrono::milliseconds(50));
      poll();
      const bool acked = has_update && last_update.seq() >= seq;
      const bool percept = command.kind != K::TakeData || percepts.count(seq);
      const bool result = !motion || motion_results.count(seq);
      if (acked && percept && result && (last_update.seq() > seq || mirror_has(last_update))) break;
      // Liveness: name a service the cycle waits for that is gone. One that
      // never announced itself may still be starting: it gets the discovery timeout.
      for (const auto& service : needed) {
        const std::string why = watch->gone(service);
        if (why.empty()) continue;
        const bool never = !watch->seen(service);
        const auto waited = Clock::now() - started;
        if (never && waited < options.discovery_timeout) continue;
        const std::string what = never ? fmt::format("service '{}' of robot '{}' has not announced itself within {} ms (is it running on this domain?)", service,
                                                     robot, options.discovery_timeout.count())
                                       : fmt::format("service '{}' of robot '{}' is gone ({})", service, robot, why);
        if (!options.wait_for_lost_services) return Error{ErrorCode::NotFound, fmt::format("{}; cycle {} needs it", what, seq)};
        if (reported.insert(service).second) spdlog::warn("executor: waiting: {}", what);
      }
      if (Clock::now() - sent > options.ack_timeout) {
        spdlog::warn("executor: cycle {} ({}) not done after {} ms ({}), sending it again", seq, executor::describe(command), options.ack_timeout.count(),
                     !acked ? "no acknowledgement from the belief store" : !percept ? "no WP set from perception" : !result ? "no result from motion"
                                                                                                                   : "the store's beliefs have not all arrived: " + [&] {
                                                                                                                       std::string m;
                                                                                                                       mirror_has(last_update, &m);
                                                                                                                       return m;
                                                                                                                     }());
        actions->write(&a);
        sent = Clock::now();
      }
    }
    executor::CycleResult out;
    if (command.kind == K::TakeData) {
      out.percept = percepts.at(seq);
      if (auto it = corner_images.find(seq); it != corner_images.end()) out.corner_image = it->second;
      has_frame_truth = has_truth;
      frame_truth = current_truth;
    }
    if (motion) {
      const auto& r = motion_results.at(seq);
      if (!r.ok()) return Error{ErrorCode::Invalid, fmt::format("motion refused cycle {}: {}", seq, r.message().to_string())};
      out.bumped = r.bumped();
      out.executed_rad = r.executed_rad();
      out.executed_m = r.executed_m();
      last_motion_seq = seq;
      if (auto odom = pose_from_wire(r.odom_T_robot(), "odom_T_robot")) odometry.push_back({seq, *odom});
      if (r.has_truth())
        if (auto t = pose_from_wire(r.truth_T_robot(), "truth_T_robot")) {
          truth.push_back({seq, *t});
          current_truth = *t;
          has_truth = true;
        }
    }
    out.world_frame_known = last_update.world_frame_known();
    out.belief_count = last_update.belief_count();
    out.landmarks_matched = last_update.landmarks_matched();
    out.lost = last_update.lost();
    out.store_note = last_update.note();
    out.floor_free_m2 = last_update.floor_free_m2();
    out.floor_boundary_m = last_update.floor_boundary_m();
    return out;
  }

  [[nodiscard]] const executor::BeliefView& beliefs() const override { return view; }
};

ExecutorNode::ExecutorNode(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

ExecutorNode::~ExecutorNode() {
  impl_->announcer.reset();
  impl_->watch.reset();
  impl_->participant.reset();
}

Expected<std::unique_ptr<ExecutorNode>> ExecutorNode::start(const NodeOptions& options, const ExecutorNodeOptions& executor_options) {
  auto impl = std::make_unique<Impl>();
  impl->robot = options.robot_id;
  impl->options = executor_options;
  if (executor_options.start_truth) {
    impl->has_truth = true;
    impl->current_truth = *executor_options.start_truth;
    impl->truth.push_back({0, *executor_options.start_truth});
  }
  auto participant = dds::Participant::create(options.domain_id, "wpca-executor", {options.robot_id});
  if (!participant) return participant.error();
  impl->participant = std::move(*participant);
  impl->announcer = std::make_unique<Announcer>(*impl->participant, options.robot_id, "executor");
  impl->watch = std::make_unique<ServiceWatch>(*impl->participant, options.robot_id, executor_options.liveness_timeout);
  auto actions = impl->participant->writer<msg::ActionPubSubType>(dds::kActions);
  auto status = impl->participant->writer<msg::PlanStatusPubSubType>(dds::kPlanStatus);
  auto updates = impl->participant->reader<msg::BeliefUpdatePubSubType>(dds::kBeliefUpdates);
  auto beliefs_in = impl->participant->reader<msg::BeliefPubSubType>(dds::kBeliefs, &impl->lost_beliefs);
  auto wp_sets = impl->participant->reader<msg::WpSetPubSubType>(dds::kWpSets, &impl->lost_wp_sets);
  auto results = impl->participant->reader<msg::ActionResultPubSubType>(dds::kActionResults);
  if (!actions) return actions.error();
  if (!status) return status.error();
  if (!updates) return updates.error();
  if (!beliefs_in) return beliefs_in.error();
  if (!wp_sets) return wp_sets.error();
  if (!results) return results.error();
  impl->actions = *actions;
  impl->status = *status;
  impl->updates = *updates;
  impl->beliefs_in = *beliefs_in;
  impl->wp_sets = *wp_sets;
  impl->results = *results;
  for (auto* r : {impl->updates, impl->beliefs_in, impl->wp_sets, impl->results}) impl->waiter.attach(r);
  impl->announcer->state(msg::SERVICE_RUNNING, "plan executor");
  return std::unique_ptr<ExecutorNode>(new ExecutorNode(std::move(impl)));
}

Expected<std::uint64_t> ExecutorNode::wait_for_store() {
  Impl& s = *impl_;
  const auto until = Clock::now() + s.options.discovery_timeout;
  while (Clock::now() < until) {
    s.waiter.wait(std::chrono::milliseconds(100));
    s.poll();
    if (s.watch->gone("beliefs").empty() && s.view.size() > 0) {
      // A resumed store re-acknowledges its last cycle (transient-local): give it a moment.
      const auto settle = Clock::now() + std::chrono::milliseconds(300);
      while (Clock::now() < settle) {
        s.waiter.wait(std::chrono::milliseconds(50));
        s.poll();
      }
      return s.has_update ? static_cast<std::uint64_t>(s.last_update.seq()) : 0;
    }
  }
  return Error{ErrorCode::NotFound, fmt::format("no belief store of robot '{}' answered within {} ms (is `wpca service beliefs` running on this domain?)",
                                                s.robot, s.options.discovery_timeout.count())};
}

executor::Ports& ExecutorNode::ports() { return *impl_; }

void ExecutorNode::publish_status(const executor::CycleReport& report, bool done, const std::string& message) {
  msg::PlanStatus st;
  st.robot(impl_->robot);
  st.seq(report.seq);
  st.goal(report.goal.substr(0, 63));
  st.plan(report.plan.substr(0, 63));
  st.state(report.state.substr(0, 63));
  st.command(report.action.substr(0, 127));
  st.done(done);
  st.message(message.substr(0, 255));
  impl_->status->write(&st);
}

const std::vector<ExecutorNode::Stamped>& ExecutorNode::odometry() const { return impl_->odometry; }
const std::vector<ExecutorNode::Stamped>& ExecutorNode::truth() const { return impl_->truth; }

bool ExecutorNode::truth_at_last_frame(Eigen::Isometry3d& world_T_robot) const {
  if (impl_->has_frame_truth) world_T_robot = impl_->frame_truth;
  return impl_->has_frame_truth;
}

}  // namespace wpca::nodes
