// The belief store over DDS (thesis §3.6.4-§3.6.5; DESIGN.md §3):
//   wpca/wp_sets, wpca/belief_proposals, wpca/query_requests in;
//   wpca/beliefs (keyed, transient-local), wpca/belief_updates (the
//   lockstep acknowledgement), wpca/query_replies out, all three in the
//   robot's partition wpca/<robot> (a reply is bound to its store so).
// Each frame is revised, committed to SQLite in one transaction, and only
// then published: what a reader sees is on disk.
#include <mutex>

#include <fmt/format.h>

#include "common.hpp"
#include "convert.hpp"
#include "wpca/beliefs/persistence.hpp"
#include "wpca/beliefs/store.hpp"
#include "wpca/nodes/beliefs_node.hpp"

namespace wpca::nodes {

namespace {
constexpr std::size_t kReplyBound = 4096;      // ShapeQueryReply.matches
constexpr std::size_t kUpdateChangeBound = 8192;  // BeliefUpdate.changes

msg::ChangeKind change_kind(beliefs::Change::Kind k) {
  switch (k) {
    case beliefs::Change::Kind::Added: return msg::CHANGE_ADDED;
    case beliefs::Change::Kind::Merged: return msg::CHANGE_MERGED;
    case beliefs::Change::Kind::Updated: return msg::CHANGE_UPDATED;
    case beliefs::Change::Kind::Removed: return msg::CHANGE_REMOVED;
  }
  return msg::CHANGE_UPDATED;
}
}  // namespace

struct BeliefsNode::Impl {
  std::unique_ptr<dds::Participant> participant;
  std::unique_ptr<Announcer> announcer;
  LostSampleLogger lost_wp_sets{dds::kWpSets.name}, lost_proposals{dds::kBeliefProposals.name}, lost_queries{dds::kQueryRequests.name};
  eprosima::fastdds::dds::DataReader *wp_sets = nullptr, *proposals = nullptr, *requests = nullptr, *actions = nullptr, *results = nullptr;
  eprosima::fastdds::dds::DataWriter *beliefs_out = nullptr, *updates = nullptr, *replies = nullptr;
  std::unique_ptr<beliefs::BeliefStore> store;
  std::unique_ptr<beliefs::BeliefDb> db;
  mutable std::mutex mutex;  // the store: revised by one thread, queried by the other
  std::function<void(const BeliefsProgress&)> on_frame;
  std::atomic<bool> stop{false};
  std::thread revise_worker, query_worker;
  std::string robot;
  mutable std::mutex failure_mutex;  // its own: polling it must not wait for a revision
  std::string failure;
  msg::BeliefUpdate last_update;

  void publish(const beliefs::Belief& b) {
    msg::Belief wire = to_wire(b, robot);
    beliefs_out->write(&wire);
  }
  void publish_removal(beliefs::BeliefId id) {
    msg::Belief key;
    key.robot(robot);
    key.id(id);
    key.removed(true);  // a tombstone: see idl/wpca.idl, Belief.removed
    beliefs_out->write(&key);
  }

  // Commits then publishes what `report` changed; false on a database failure.
  bool apply(const beliefs::FrameReport& report, const std::string& what) {
    std::vector<beliefs::Belief> upserts;
    std::vector<beliefs::BeliefId> removed;
    for (const auto& c : report.changes) {
      if (c.kind == beliefs::Change::Kind::Removed) removed.push_back(c.id);
      else if (const auto* b = store->find(c.id)) upserts.push_back(*b);
    }
    if (db) {
      beliefs::FrameRecord record;
      record.seq = report.seq;
      record.wps_in = report.wps_in;
      record.added = report.added;
      record.merged = report.merged;
      record.removed = report.removed;
      record.belief_count = report.belief_count;
      if (auto ok = db->commit(upserts, removed, store->state(), record); !ok) {
        const std::string why = fmt::format("belief database: {} (while committing {})", ok.error().message, what);
        spdlog::error("beliefs: {}", why);
        {
          std::scoped_lock lock(failure_mutex);
          failure = why;
        }
        stop = true;
        return false;
      }
    }
    for (const auto& b : upserts) publish(b);
    for (const auto id : removed) publish_removal(id);
    return true;
  }

  void acknowledge(const beliefs::FrameReport& report) {
    msg::BeliefUpdate u;
    u.robot(robot);
    u.seq(report.seq);
    u.wps_in(static_cast<std::uint32_t>(report.wps_in));
    u.added(static_cast<std::uint32_t>(report.added));
    u.merged(static_cast<std::uint32_t>(report.merged));
    u.removed(static_cast<std::uint32_t>(report.removed));
    u.belief_count(static_cast<std::uint32_t>(report.belief_count));
    u.world_frame_known(report.world_frame_known);
    u.landmarks_matched(static_cast<std::uint32_t>(report.landmarks_matched));
    u.lost(report.lost);
    u.note(report.note.substr(0, 512));
    u.floor_free_m2(report.floor_free_m2);
    u.floor_boundary_m(report.floor_boundary_m);
    for (const auto& c : report.changes) {
      if (u.changes().size() >= kUpdateChangeBound) break;
      msg::BeliefChange change;
      change.id(c.id);
      change.kind(change_kind(c.kind));
      if (const auto* b = store->find(c.id)) change.revision(b->revision);
      u.changes().push_back(change);
    }
    last_update = u;
    updates->write(&u);
  }

  void handle(const msg::WpSet& wire) {
    BeliefsProgress progress;
    progress.seq = wire.seq();
    auto reject = [&](const std::string& why) {
      progress.rejected = why;
      spdlog::warn("beliefs: rejected wp set seq {} from robot '{}': {}", wire.seq(), wire.robot().to_string(), why);
      if (on_frame) on_frame(progress);
    };
    auto obs = observation_from_wire(wire);
    if (!obs) return reject(obs.error().message);
    std::scoped_lock lock(mutex);
    finish_cycle(store->revise(*obs), wire.seq(), fmt::format("the wp set of robot '{}'", wire.robot().to_string()));
  }

  void handle(const msg::Belief& wire) {
    const std::string from = wire.robot().to_string();
    auto belief = wire.removed() ? Expected<beliefs::Belief>(Error{ErrorCode::Invalid, "removed: a proposal cannot remove a belief"}) : from_wire(wire);
    std::scoped_lock lock(mutex);
    Expected<beliefs::FrameReport> report = belief ? store->assert_belief(*belief, from) : Expected<beliefs::FrameReport>(belief.error());
    if (!report) {
      spdlog::warn("beliefs: rejected belief proposal {} from robot '{}': {}", wire.id(), from, report.error().message);
      if (on_frame) on_frame(BeliefsProgress{.rejected = report.error().message});
      return;
    }
    apply(*report, fmt::format("a belief proposal from '{}'", from));
  }

  void answer(const msg::ShapeQueryRequest& request) {
    msg::ShapeQueryReply reply;
    reply.client(request.client());
    reply.request_id(request.request_id());
    reply.robot(robot);
    const std::string asked = request.robot().to_string();
    if (!asked.empty() && asked != robot) {
      reply.error(msg::QUERY_UNKNOWN_ROBOT);
      reply.error_message(fmt::format("this store belongs to robot '{}', not '{}'", robot, asked));
      replies->write(&reply);
      return;
    }
    const std::size_t limit = request.max_results() == 0 ? kReplyBound : std::min<std::size_t>(request.max_results(), kReplyBound);
    std::scoped_lock lock(mutex);
    auto result = store->query(request.query().to_string(), limit);
    if (!result) {
      reply.error(query_error(result.error().code));
      reply.error_message(result.error().message.substr(0, 4095));
    } else {
      reply.error(msg::QUERY_OK);
      reply.total_matches(static_cast<std::uint32_t>(result->total_matches));
      for (const auto& b : result->matches) {
        if (reply.matches().size() >= limit) break;
        reply.matches().push_back(to_wire(b, robot));
      }
    }
    replies->write(&reply);
  }

  // Commits, publishes and acknowledges one cycle's report (or the reason it was refused).
  void finish_cycle(const Expected<beliefs::FrameReport>& report, std::uint64_t seq, const std::string& what) {
    BeliefsProgress progress;
    progress.seq = seq;
    if (!report) {
      progress.rejected = report.error().message;
      spdlog::warn("beliefs: rejected {} (cycle {}): {}", what, seq, report.error().message);
      if (on_frame) on_frame(progress);
      return;
    }
    if (!report->duplicate && !apply(*report, fmt::format("{} (cycle {})", what, seq))) return;
    acknowledge(*report);
    progress.wps_in = report->wps_in;
    progress.added = report->added;
    progress.merged = report->merged;
    progress.removed = report->removed;
    progress.updated = report->updated;
    progress.total = report->belief_count;
    progress.world_frame_known = report->world_frame_known;
    progress.duplicate = report->duplicate;
    if (on_frame) on_frame(progress);
  }

  // The plan actions on the store (thesis §3.6.7); take data and motions are
  // acknowledged when their WP set or their ActionResult arrives.
  void handle(const msg::Action& a) {
    if (a.robot().to_string() != robot) return;
    std::optional<beliefs::StoreCommand> command;
    switch (a.kind()) {
      case msg::ACTION_NOTHING: command = beliefs::StoreCommand::Nothing; break;
      case msg::ACTION_FORGET_NON_FLOOR: command = beliefs::StoreCommand::ForgetNonFloor; break;
      case msg::ACTION_FIND_FLOOR: command = beliefs::StoreCommand::FindFloor; break;
      case msg::ACTION_ADOPT_WORLD_FRAME: command = beliefs::StoreCommand::AdoptWorldFrame; break;
      case msg::ACTION_SET_PLAN_DONE: command = beliefs::StoreCommand::SetPlanDone; break;
      case msg::ACTION_COMBINE_WPS: command = beliefs::StoreCommand::CombineWps; break;
      case msg::ACTION_EXTEND_WPS: command = beliefs::StoreCommand::ExtendWps; break;
      case msg::ACTION_TERMINATE: command = beliefs::StoreCommand::Terminate; break;
      default: return;
    }
    std::scoped_lock lock(mutex);
    finish_cycle(store->apply(*command, a.seq()), a.seq(), beliefs::store_command_name(*command));
  }

  // Algorithm 9's result becomes the pose belief (§5.4.1).
  void handle(const msg::ActionResult& r) {
    if (r.robot().to_string() != robot) return;
    std::scoped_lock lock(mutex);
    auto odom = pose_from_wire(r.odom_T_robot(), "odom_T_robot");
    if (!odom) return finish_cycle(odom.error(), r.seq(), "a motion result");
    const Eigen::Matrix3d covariance = covariance_from_wire(r.covariance_m_rad());
    // A refused motion did not move the robot: the cycle still ends here.
    finish_cycle(r.ok() ? store->motion_update(r.seq(), *odom, covariance) : store->apply(beliefs::StoreCommand::Nothing, r.seq()), r.seq(),
                 "a motion result");
  }

  void run_revisions() {
    DataWaiter waiter;
    for (auto* r : {wp_sets, actions, results, proposals}) waiter.attach(r);
    constexpr auto now = std::chrono::milliseconds(0);
    while (!stop) {
      waiter.wait(std::chrono::milliseconds(100));
      take_all<msg::WpSet>(wp_sets, [&](const msg::WpSet& s) {
        if (!stop) handle(s);
      }, now);
      take_all<msg::Action>(actions, [&](const msg::Action& a) {
        if (!stop) handle(a);
      }, now);
      take_all<msg::ActionResult>(results, [&](const msg::ActionResult& r) {
        if (!stop) handle(r);
      }, now);
      take_all<msg::Belief>(proposals, [&](const msg::Belief& b) {
        if (!stop) handle(b);
      }, now);
    }
  }
  void run_queries() {
    while (!stop) take_all<msg::ShapeQueryRequest>(requests, [&](const msg::ShapeQueryRequest& r) { answer(r); });
  }
};

BeliefsNode::BeliefsNode(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

BeliefsNode::~BeliefsNode() {
  impl_->stop = true;
  if (impl_->revise_worker.joinable()) impl_->revise_worker.join();
  if (impl_->query_worker.joinable()) impl_->query_worker.join();
  impl_->announcer.reset();
  impl_->participant.reset();
}

Expected<std::unique_ptr<BeliefsNode>> BeliefsNode::start(const NodeOptions& options, std::unique_ptr<beliefs::BeliefStore> store,
                                                          std::unique_ptr<beliefs::BeliefDb> db, std::function<void(const BeliefsProgress&)> on_frame) {
  if (!store) return Error{ErrorCode::Invalid, "the beliefs service has no store"};
  // Its replies go in wpca/<robot>, where clients read them: no robot, no answer would reach one.
  if (auto id = dds::check_robot_id(options.robot_id); !id) return Error{ErrorCode::Invalid, "the beliefs service: " + id.error().message};
  auto impl = std::make_unique<Impl>();
  impl->robot = options.robot_id;
  impl->store = std::move(store);
  impl->db = std::move(db);
  impl->on_frame = std::move(on_frame);
  std::optional<beliefs::FrameRecord> resumed;
  if (impl->db) {
    // Every committed belief comes back; an empty db gets the innate ones.
    auto loaded = impl->db->load();
    if (!loaded) return loaded.error();
    // A damaged floor map is damaged state like any other: resuming without
    // it would map the floor again over beliefs that say it was mapped.
    if (loaded->floor_map_error) return *loaded->floor_map_error;
    if (!loaded->beliefs.empty()) {
      if (auto ok = impl->store->restore(std::move(loaded->beliefs), loaded->state, std::move(loaded->adopted)); !ok) return ok.error();
      resumed = loaded->last_frame;
    } else {
      beliefs::FrameRecord initial;
      initial.belief_count = impl->store->size();
      if (auto ok = impl->db->commit(impl->store->all(), {}, impl->store->state(), initial); !ok) return ok.error();
    }
  }
  auto participant = dds::Participant::create(options.domain_id, "wpca-beliefs", {options.robot_id});
  if (!participant) return participant.error();
  impl->participant = std::move(*participant);
  impl->announcer = std::make_unique<Announcer>(*impl->participant, options.robot_id, "beliefs");
  auto beliefs_out = impl->participant->writer<msg::BeliefPubSubType>(dds::kBeliefs);
  auto updates = impl->participant->writer<msg::BeliefUpdatePubSubType>(dds::kBeliefUpdates);
  auto replies = impl->participant->writer<msg::ShapeQueryReplyPubSubType>(dds::kQueryReplies);
  if (!beliefs_out) return beliefs_out.error();
  if (!updates) return updates.error();
  if (!replies) return replies.error();
  impl->beliefs_out = *beliefs_out;
  impl->updates = *updates;
  impl->replies = *replies;
  for (const auto& b : impl->store->all()) impl->publish(b);
  if (resumed) {  // a sensor waiting for this frame's ack goes on
    beliefs::FrameReport report;
    report.seq = resumed->seq;
    report.wps_in = resumed->wps_in;
    report.added = resumed->added;
    report.merged = resumed->merged;
    report.removed = resumed->removed;
    report.belief_count = impl->store->size();
    report.world_frame_known = impl->store->world_frame_known();
    impl->acknowledge(report);
  }
  auto wp_sets = impl->participant->reader<msg::WpSetPubSubType>(dds::kWpSets, &impl->lost_wp_sets);
  auto proposals = impl->participant->reader<msg::BeliefPubSubType>(dds::kBeliefProposals, &impl->lost_proposals);
  auto requests = impl->participant->reader<msg::ShapeQueryRequestPubSubType>(dds::kQueryRequests, &impl->lost_queries);
  if (!wp_sets) return wp_sets.error();
  if (!proposals) return proposals.error();
  if (!requests) return requests.error();
  auto actions = impl->participant->reader<msg::ActionPubSubType>(dds::kActions);
  auto results = impl->participant->reader<msg::ActionResultPubSubType>(dds::kActionResults);
  if (!actions) return actions.error();
  if (!results) return results.error();
  impl->actions = *actions;
  impl->results = *results;
  impl->wp_sets = *wp_sets;
  impl->proposals = *proposals;
  impl->requests = *requests;
  Impl* raw = impl.get();
  impl->revise_worker = std::thread([raw] { raw->run_revisions(); });
  impl->query_worker = std::thread([raw] { raw->run_queries(); });
  raw->announcer->state(msg::SERVICE_RUNNING, resumed ? fmt::format("resumed after frame seq {}", resumed->seq) : std::string("started"));
  return std::unique_ptr<BeliefsNode>(new BeliefsNode(std::move(impl)));
}

std::uint64_t BeliefsNode::last_seq() const {
  std::scoped_lock lock(impl_->mutex);
  return impl_->last_update.seq();
}

Expected<beliefs::AdoptReport> BeliefsNode::adopt(const std::vector<beliefs::Belief>& set, const beliefs::Adoption& how) {
  std::scoped_lock lock(impl_->mutex);
  Impl& m = *impl_;
  // The store is copied first: should the database refuse the transaction,
  // the store goes back to what is on disk (all or nothing, rule 5).
  const beliefs::BeliefStore before = *m.store;
  auto report = m.store->adopt(set, how);
  if (!report) return report.error();
  std::vector<beliefs::Belief> upserts;
  std::vector<beliefs::BeliefId> removed;
  for (const auto& c : report->changes.changes) {
    if (c.kind == beliefs::Change::Kind::Removed) removed.push_back(c.id);
    else if (const auto* b = m.store->find(c.id)) upserts.push_back(*b);
  }
  if (m.db) {
    beliefs::FrameRecord record;
    record.seq = report->changes.seq;
    record.added = report->added;
    record.merged = report->merged;
    record.belief_count = m.store->size();
    if (auto ok = m.db->commit_adoption(upserts, removed, m.store->state(), report->adopted, record); !ok) {
      *m.store = before;
      return Error{ok.error().code, fmt::format("belief database: {} (the adoption from '{}' was rolled back)", ok.error().message, how.source_robot)};
    }
  }
  for (const auto& b : upserts) m.publish(b);
  for (const auto id : removed) m.publish_removal(id);
  spdlog::info("beliefs: adopted {} belief(s) of '{}': {} added, {} merged, {} skipped", report->received, how.source_robot, report->added,
               report->merged, report->skipped.size());
  return report;
}

Expected<std::vector<beliefs::Belief>> BeliefsNode::belief_set(const std::string& query) const {
  std::scoped_lock lock(impl_->mutex);
  auto result = impl_->store->query(query);
  if (!result) return result.error();
  return std::move(result->matches);
}

std::vector<beliefs::Belief> BeliefsNode::snapshot() const {
  std::scoped_lock lock(impl_->mutex);
  return impl_->store->all();
}

mapping::FloorMap BeliefsNode::floor_map() const {
  std::scoped_lock lock(impl_->mutex);
  return impl_->store->floor_map();
}

beliefs::StoreState BeliefsNode::state() const {
  std::scoped_lock lock(impl_->mutex);
  return impl_->store->state();
}

bool BeliefsNode::world_frame_pending() const {
  std::scoped_lock lock(impl_->mutex);
  return impl_->store->world_frame_pending();
}

std::string BeliefsNode::failure() const {
  std::scoped_lock lock(impl_->failure_mutex);
  return impl_->failure;
}

}  // namespace wpca::nodes
