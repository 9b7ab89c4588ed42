// Fleet sharing over DDS (issue 10 §1, §2, §4): robots in their own
// partitions find each other, see each other go and come back, drop samples
// that claim another robot, and trade belief sets in chunks; a peer that
// stops mid-transfer fails the transfer and nothing partial is returned.
// Each test has its own DDS domain id (rule 6): 160..169, 186.
#include <gtest/gtest.h>

#include <poll.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cmath>
#include <functional>
#include <limits>
#include <mutex>
#include <csignal>
#include <filesystem>
#include <random>
#include <thread>

#include <fastdds/dds/subscriber/SampleInfo.hpp>

#include "wpca/beliefs/persistence.hpp"
#include "wpca/beliefs/store.hpp"
#include "wpca/dds/participant.hpp"
#include "wpca/msg/wpcaPubSubTypes.h"
#include "wpca/nodes/fleet_node.hpp"
#include "wpca/nodes/nodes.hpp"

namespace {

using namespace std::chrono_literals;
using wpca::nodes::FleetNode;
using wpca::nodes::FleetOptions;
using wpca::nodes::PeerInfo;

FleetOptions fast_options() {
  FleetOptions o;
  o.heartbeat = 200ms;
  o.gone_after = 1000ms;
  o.transfer_timeout = 1500ms;
  o.discovery_timeout = 10s;
  return o;
}

std::optional<PeerInfo> peer(const FleetNode& node, const std::string& name) {
  for (const auto& p : node.peers())
    if (p.robot == name) return p;
  return std::nullopt;
}

template <class Pred>
bool eventually(Pred pred, std::chrono::milliseconds timeout = 10s) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!pred()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(20ms);
  }
  return true;
}

// The store a real `wpca run` wrote (tests/beliefs/data/beliefs_v3.db),
// copied to a file of the test's own and loaded (migrated to the current schema).
wpca::Expected<wpca::beliefs::Loaded> real_store(const std::string& copy_name) {
  const std::string file = ::testing::TempDir() + "/" + copy_name + ".db";
  std::filesystem::remove(file);
  std::filesystem::copy_file(WPCA_TEST_DATA_DIR "/beliefs_v3.db", file);
  auto db = wpca::beliefs::BeliefDb::open_existing(file);
  if (!db) return db.error();
  return db->load();
}

// n plane beliefs of a robot's store, ids 13.., in its world frame.
std::vector<wpca::beliefs::Belief> planes(std::size_t n, const std::string& source) {
  std::vector<wpca::beliefs::Belief> out;
  for (std::size_t i = 0; i < n; ++i) {
    wpca::beliefs::Belief b;
    b.id = static_cast<wpca::beliefs::BeliefId>(13 + i);
    b.type = wpca::beliefs::BeliefType::Plane;
    b.name = "plane_" + std::to_string(b.id);
    const double offset = 0.5 + 0.01 * static_cast<double>(i);
    b.set(wpca::beliefs::PlaneValue{{1, 0, 0}, offset, {offset, 0.5, 1.0}, 2.0});
    b.set_sigma(wpca::beliefs::PlaneSigma{0.01, 0.01});
    b.wp = "e wr R2";
    b.source_robot = source;
    b.revision = 1;
    b.observations = 1;
    b.frame = wpca::beliefs::Frame::World;
    out.push_back(b);
  }
  return out;
}

TEST(Fleet, RobotsDiscoverEachOtherAndSeeWhatTheOthersRunAndKnow) {
  constexpr int kDomain = 161;
  auto alpha = FleetNode::start({kDomain, "alpha"}, fast_options());
  auto bravo = FleetNode::start({kDomain, "bravo"}, fast_options());
  ASSERT_TRUE(alpha) << alpha.error().message;
  ASSERT_TRUE(bravo) << bravo.error().message;
  wpca::nodes::RobotState s;
  s.program = "examples/plans/find_world_frame.wp";
  s.plan = "find_world_frame";
  s.state = "s5";
  s.last_cycle = 17;
  s.belief_count = 42;
  s.world_frame_known = true;
  (*bravo)->update(s);
  ASSERT_TRUE(eventually([&] {
    auto p = peer(**alpha, "bravo");
    return p && p->state.last_cycle == 17;
  }));
  const auto p = *peer(**alpha, "bravo");
  EXPECT_TRUE(p.alive);
  EXPECT_EQ(p.state.plan, "find_world_frame");
  EXPECT_EQ(p.state.state, "s5");
  EXPECT_EQ(p.state.belief_count, 42u);
  EXPECT_TRUE(p.state.world_frame_known);
  EXPECT_GT(p.pid, 0u);
  ASSERT_TRUE(eventually([&] { return peer(**bravo, "alpha").has_value(); }));
  EXPECT_FALSE(peer(**alpha, "alpha")) << "a robot does not list itself";
  // An observer (wpca fleet) sees both and is seen by neither.
  auto observer = FleetNode::start({kDomain, ""}, fast_options());
  ASSERT_TRUE(observer);
  ASSERT_TRUE(eventually([&] { return (*observer)->peers().size() == 2; }));
  std::this_thread::sleep_for(500ms);
  EXPECT_EQ((*alpha)->peers().size(), 1u);
}

TEST(Fleet, ARobotThatDisappearsIsGoneWithinSecondsAndSeenAgainWhenItComesBack) {
  constexpr int kDomain = 162;
  std::mutex mutex;
  std::vector<std::string> events, details;
  auto alpha = FleetNode::start({kDomain, "alpha"}, fast_options(), {}, [&](const wpca::nodes::FleetEvent& e) {
    std::scoped_lock lock(mutex);
    events.push_back(std::string(wpca::nodes::fleet_event_name(e.kind)) + " " + e.robot);
    details.push_back(e.detail);
  });
  ASSERT_TRUE(alpha);
  auto bravo = FleetNode::start({kDomain, "bravo"}, fast_options());
  ASSERT_TRUE(bravo);
  ASSERT_TRUE(eventually([&] { return peer(**alpha, "bravo") && peer(**alpha, "bravo")->alive; }));
  // While bravo's heartbeats come it is never reported gone...
  std::this_thread::sleep_for(3 * fast_options().gone_after);
  {
    std::scoped_lock lock(mutex);
    ASSERT_EQ(events, (std::vector<std::string>{"joined bravo"})) << "reported gone while its heartbeats came";
  }
  EXPECT_TRUE(peer(**alpha, "bravo")->alive);
  bravo->reset();  // gone: no goodbye
  // ...once they stop it is, within the deadline (seconds), and only after a
  // silence of gone_after (1 s) by alpha's own account (the event's detail
  // and the peer table), not by this test's clock.
  ASSERT_TRUE(eventually([&] { return !peer(**alpha, "bravo")->alive; }, 5s));
  {
    std::scoped_lock lock(mutex);
    ASSERT_EQ(events, (std::vector<std::string>{"joined bravo", "gone bravo"}));
    ASSERT_EQ(details.size(), 2u);
    double silent_s = 0;
    ASSERT_EQ(std::sscanf(details[1].c_str(), "silent for %lf s", &silent_s), 1) << details[1];
    EXPECT_GE(silent_s, 1.0) << "gone before its heartbeats stopped for gone_after: " << details[1];
  }
  EXPECT_GE(peer(**alpha, "bravo")->silent_s, 1.0);

  wpca::nodes::RobotState s;
  s.last_cycle = 99;
  auto again = FleetNode::start({kDomain, "bravo"}, fast_options());
  ASSERT_TRUE(again);
  (*again)->update(s);
  ASSERT_TRUE(eventually([&] {
    auto p = peer(**alpha, "bravo");
    return p && p->alive && p->state.last_cycle == 99;
  }));
  EXPECT_EQ(peer(**alpha, "bravo")->comebacks, 1);
  std::scoped_lock lock(mutex);
  EXPECT_EQ(events, (std::vector<std::string>{"joined bravo", "gone bravo", "back bravo"}));
}

TEST(Fleet, ASampleClaimingAnotherRobotThanItsPartitionIsDropped) {
  constexpr int kDomain = 163;
  auto alpha = FleetNode::start({kDomain, "alpha"}, fast_options());
  ASSERT_TRUE(alpha);
  // Mallory writes in her own partition but claims to be bravo.
  auto mallory = wpca::dds::Participant::create(kDomain, "mallory", {"mallory"});
  ASSERT_TRUE(mallory);
  auto w = (*mallory)->writer<wpca::msg::RobotStatusPubSubType>(wpca::dds::kFleet);
  ASSERT_TRUE(w);
  ASSERT_TRUE(wpca::dds::wait_matched(*w, 1, 10s));
  wpca::msg::RobotStatus forged;
  forged.robot("bravo");
  forged.heartbeat(1);
  forged.belief_count(1000);
  ASSERT_TRUE((*w)->write(&forged));
  ASSERT_TRUE(eventually([&] { return (*alpha)->ownership_drops() >= 1; }));
  EXPECT_FALSE(peer(**alpha, "bravo")) << "the forged status was accepted";
  // The same writer telling the truth is heard.
  wpca::msg::RobotStatus honest;
  honest.robot("mallory");
  honest.heartbeat(2);
  ASSERT_TRUE((*w)->write(&honest));
  ASSERT_TRUE(eventually([&] { return peer(**alpha, "mallory").has_value(); }));
}

TEST(Fleet, PartitionsKeepOneRobotsTopicsFromAnother) {
  constexpr int kDomain = 164;
  auto a = wpca::dds::Participant::create(kDomain, "a", {"alpha"});
  auto b = wpca::dds::Participant::create(kDomain, "b", {"bravo"});
  auto watcher = wpca::dds::Participant::create(kDomain, "watcher");
  ASSERT_TRUE(a && b && watcher);
  auto writer = (*a)->writer<wpca::msg::BeliefPubSubType>(wpca::dds::kBeliefs);
  auto same_robot = (*a)->reader<wpca::msg::BeliefPubSubType>(wpca::dds::kBeliefs);
  auto other_robot = (*b)->reader<wpca::msg::BeliefPubSubType>(wpca::dds::kBeliefs);
  auto fleet = (*watcher)->fleet_reader<wpca::msg::BeliefPubSubType>(wpca::dds::kBeliefs);
  ASSERT_TRUE(writer && same_robot && other_robot && fleet);
  ASSERT_TRUE(wpca::dds::wait_matched(*fleet, 1, 10s));
  wpca::msg::Belief belief;
  belief.robot("alpha");
  belief.id(13);
  ASSERT_TRUE((*writer)->write(&belief));
  wpca::msg::Belief got;
  eprosima::fastdds::dds::SampleInfo info;
  ASSERT_TRUE((*fleet)->wait_for_unread_message(eprosima::fastrtps::Duration_t(10, 0)));
  ASSERT_EQ((*fleet)->take_next_sample(&got, &info), ReturnCode_t::RETCODE_OK);
  EXPECT_EQ((*watcher)->sample_robot(info), "alpha") << "the writer's partition names its robot";
  ASSERT_TRUE((*same_robot)->wait_for_unread_message(eprosima::fastrtps::Duration_t(10, 0)));
  EXPECT_FALSE((*other_robot)->wait_for_unread_message(eprosima::fastrtps::Duration_t(0, 500'000'000)))
      << "robot bravo's services received robot alpha's belief";
  eprosima::fastdds::dds::SubscriptionMatchedStatus matched;
  (*other_robot)->get_subscription_matched_status(matched);
  EXPECT_EQ(matched.current_count, 0);
}

TEST(Fleet, ABeliefSetArrivesWholeInBoundedChunksUnderFlowControl) {
  constexpr int kDomain = 165;
  const auto set = planes(1000, "alpha");
  std::atomic<int> served{0};
  auto alpha = FleetNode::start({kDomain, "alpha"}, fast_options(), [&](const std::string& query) -> wpca::Expected<std::vector<wpca::beliefs::Belief>> {
    ++served;
    if (query != "*") return wpca::Error{wpca::ErrorCode::Parse, "1:1: syntax error in '" + query + "'"};
    return set;
  });
  auto bravo = FleetNode::start({kDomain, "bravo"}, fast_options());
  ASSERT_TRUE(alpha && bravo);
  wpca::nodes::FetchOptions f;
  f.beliefs_per_chunk = 64;
  f.window = 2;
  auto got = (*bravo)->fetch("alpha", f);
  ASSERT_TRUE(got) << got.error().message;
  EXPECT_EQ(got->chunks, 16u) << "1000 beliefs in chunks of 64";
  ASSERT_EQ(got->beliefs.size(), set.size());
  for (std::size_t i = 0; i < set.size(); ++i) {
    EXPECT_EQ(got->beliefs[i].id, set[i].id);
    EXPECT_EQ(got->beliefs[i].flat_value(), set[i].flat_value());  // through the wire, number for number
    EXPECT_EQ(got->beliefs[i].source_robot, "alpha");
  }
  EXPECT_TRUE(eventually([&] { return (*alpha)->transfers_served() == 1; }));

  // A query the peer cannot answer: an error naming it, nothing received.
  f.query = "e wr wr";
  auto bad = (*bravo)->fetch("alpha", f);
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("syntax error"), std::string::npos) << bad.error().message;
}

TEST(Fleet, APeerThatStopsMidTransferFailsItAndNothingPartialIsReturned) {
  constexpr int kDomain = 166;
  const auto set = planes(20000, "alpha");
  auto alpha = FleetNode::start({kDomain, "alpha"}, fast_options(), [&](const std::string&) -> wpca::Expected<std::vector<wpca::beliefs::Belief>> {
    return set;
  });
  auto bravo = FleetNode::start({kDomain, "bravo"}, fast_options());
  ASSERT_TRUE(alpha && bravo);
  wpca::nodes::FetchOptions f;
  f.beliefs_per_chunk = 10;  // 2000 chunks, one in flight at a time: slow enough to interrupt
  f.window = 1;
  std::thread killer([&] {
    eventually([&] { return false; }, 300ms);
    alpha->reset();
  });
  auto got = (*bravo)->fetch("alpha", f);
  killer.join();
  ASSERT_FALSE(got) << "a transfer interrupted after 300 ms completed: " << got->beliefs.size() << " beliefs";
  EXPECT_NE(got.error().message.find("stopped sending"), std::string::npos) << got.error().message;
}

TEST(Fleet, AHostilePeersBadBeliefSetsAreRejectedWithTheReason) {
  constexpr int kDomain = 160;
  auto bravo = FleetNode::start({kDomain, "bravo"}, fast_options());
  ASSERT_TRUE(bravo);
  // Mallory answers every request herself, with whatever `forge` makes.
  auto mallory = wpca::dds::Participant::create(kDomain, "mallory", {"mallory"});
  ASSERT_TRUE(mallory);
  auto requests = (*mallory)->fleet_reader<wpca::msg::BeliefSetRequestPubSubType>(wpca::dds::kBeliefSetRequests);
  auto chunks = (*mallory)->writer<wpca::msg::BeliefSetChunkPubSubType>(wpca::dds::kBeliefSetChunks);
  ASSERT_TRUE(requests && chunks);
  std::mutex mutex;
  std::function<void(wpca::msg::BeliefSetChunk&)> forge;
  std::atomic<bool> stop{false};
  std::thread answering([&] {
    while (!stop) {
      if (!(*requests)->wait_for_unread_message(eprosima::fastrtps::Duration_t(0, 50'000'000))) continue;
      wpca::msg::BeliefSetRequest r;
      eprosima::fastdds::dds::SampleInfo info;
      while ((*requests)->take_next_sample(&r, &info) == ReturnCode_t::RETCODE_OK) {
        if (!info.valid_data) continue;
        wpca::msg::BeliefSetChunk c;
        c.robot("mallory");
        c.requester(r.requester());
        c.request_id(r.request_id());
        c.count(1);
        c.total_beliefs(1);
        wpca::msg::Belief b;
        b.robot("mallory");
        b.id(13);
        b.type(wpca::msg::BELIEF_PLANE);
        b.name("wall");
        b.value({1, 0, 0, 2, 2, 0, 1, 1});
        b.uncertainty({0.01, 0.01});
        b.wp("e wr R2");
        b.source_robot("mallory");
        b.frame(wpca::msg::FRAME_WORLD);
        c.beliefs().push_back(b);
        {
          std::scoped_lock lock(mutex);
          forge(c);
        }
        (*chunks)->write(&c);
      }
    }
  });
  struct Case {
    const char* what;
    std::function<void(wpca::msg::BeliefSetChunk&)> forge;
    const char* expected;  // in the error message
  };
  const std::vector<Case> cases{
      {"a NaN", [](auto& c) { c.beliefs()[0].value()[3] = std::nan(""); }, "NaN"},
      {"an infinite uncertainty", [](auto& c) { c.beliefs()[0].uncertainty()[0] = std::numeric_limits<double>::infinity(); }, "uncertainty"},
      {"an unknown type", [](auto& c) { c.beliefs()[0].type(static_cast<wpca::msg::BeliefType>(40)); }, "type"},
      {"an unparsable WP", [](auto& c) { c.beliefs()[0].wp("e wr R2 wr ((("); }, "belief 13"},
      {"an oversized value", [](auto& c) { c.beliefs()[0].value(std::vector<double>(40, 1.0)); }, "value"},
      {"another robot's belief", [](auto& c) { c.beliefs()[0].robot("alpha"); }, "robot 'alpha'"},
      {"a source robot that is not the partition's", [](auto& c) { c.beliefs()[0].source_robot("alpha"); }, "alpha"},
      {"a chunk index out of range", [](auto& c) { c.index(5); }, "index"},
  };
  wpca::nodes::FetchOptions f;
  f.timeout = 5s;
  for (const auto& k : cases) {
    {
      std::scoped_lock lock(mutex);
      forge = k.forge;
    }
    auto got = (*bravo)->fetch("mallory", f);
    EXPECT_FALSE(got) << k.what << " was accepted";
    if (!got) EXPECT_NE(got.error().message.find(k.expected), std::string::npos) << k.what << ": " << got.error().message;
  }
  // A chunk that claims to come from alpha but is written in mallory's partition is dropped, not taken.
  {
    std::scoped_lock lock(mutex);
    forge = [](auto& c) {
      c.robot("alpha");
      c.beliefs()[0].robot("alpha");
      c.beliefs()[0].source_robot("alpha");
    };
  }
  f.timeout = 3s;
  auto forged = (*bravo)->fetch("alpha", f);
  EXPECT_FALSE(forged) << "a chunk from the wrong partition was taken";
  EXPECT_GE((*bravo)->ownership_drops(), 1u);
  // And an honest answer afterwards is taken: nothing stuck.
  {
    std::scoped_lock lock(mutex);
    forge = [](auto&) {};
  }
  f.timeout = 10s;
  auto honest = (*bravo)->fetch("mallory", f);
  EXPECT_TRUE(honest) << honest.error().message;
  if (honest) EXPECT_EQ(honest->beliefs.size(), 1u);
  stop = true;
  answering.join();
}

// bravo's store for the SIGKILL test: it knows its world frame (so alpha's
// world-frame planes have somewhere to go) and holds three planes of its own,
// alpha's first three lie on them.
std::unique_ptr<wpca::beliefs::BeliefStore> bravo_store() {
  auto store = std::make_unique<wpca::beliefs::BeliefStore>("bravo");
  wpca::beliefs::StoreState state = store->state();
  state.world_frame_known = true;
  state.next_id = 16;
  if (auto ok = store->restore(planes(3, "bravo"), state); !ok) throw std::runtime_error(ok.error().message);
  return store;
}

TEST(Fleet, APeerKilledWithSigkillMidTransferIsReportedAndNothingIsAdopted) {
  constexpr int kDomain = 169;
  // The peer is another process (forked before this one touches DDS: each
  // test runs in its own process), killed with -9 while it sends. It says
  // on a pipe when it has the request.
  int asked[2];
  ASSERT_EQ(pipe(asked), 0);
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    close(asked[0]);
    const auto set = planes(100000, "alpha");  // 10000 chunks of 10, one in flight: seconds, even over shared memory
    auto alpha = FleetNode::start({kDomain, "alpha"}, fast_options(), [&](const std::string&) -> wpca::Expected<std::vector<wpca::beliefs::Belief>> {
      const char byte = 'r';
      if (write(asked[1], &byte, 1) != 1) _exit(2);
      return set;
    });
    if (!alpha) _exit(1);
    wpca::nodes::RobotState s;
    s.world_frame_known = true;  // a peer FleetSync fetches
    s.belief_count = set.size();
    (*alpha)->update(s);
    for (;;) std::this_thread::sleep_for(1s);
  }
  close(asked[1]);
  struct Reap {  // whatever fails below, the child does not outlive the test
    pid_t pid;
    bool reaped = false;
    ~Reap() {
      if (!reaped) {
        kill(pid, SIGKILL);
        waitpid(pid, nullptr, 0);
      }
    }
  } reap{child};

  // bravo keeps its store in step with the fleet: FleetSync fetches alpha
  // when it joins and adopts its set through the BeliefsNode.
  auto store = wpca::nodes::BeliefsNode::start({kDomain, "bravo"}, bravo_store(), nullptr);
  ASSERT_TRUE(store) << store.error().message;
  const auto before = (*store)->snapshot();
  const auto state_before = (*store)->state();
  ASSERT_EQ(before.size(), 3u);
  std::mutex mutex;
  std::vector<wpca::nodes::FleetEvent> fleet_events;
  auto bravo = FleetNode::start({kDomain, "bravo"}, fast_options(), {}, [&](const wpca::nodes::FleetEvent& e) {
    std::scoped_lock lock(mutex);
    fleet_events.push_back(e);
  });
  ASSERT_TRUE(bravo);
  std::vector<wpca::nodes::SyncEvent> events;
  wpca::nodes::SyncOptions so;
  so.fetch = {"*", false, 10, 1};  // 10000 chunks, one in flight
  so.retry = std::chrono::hours(1);  // one attempt
  auto sync = wpca::nodes::FleetSync::start(**bravo, **store, so, [&](const wpca::nodes::SyncEvent& e) {
    std::scoped_lock lock(mutex);
    events.push_back(e);
  });
  ASSERT_TRUE(sync);
  auto has = [&](wpca::nodes::SyncEvent::Kind kind) {
    std::scoped_lock lock(mutex);
    return std::any_of(events.begin(), events.end(), [&](const auto& e) { return e.kind == kind && e.peer == "alpha"; });
  };

  // alpha has the request; a moment of chunks, then -9.
  pollfd wait_for{asked[0], POLLIN, 0};
  ASSERT_EQ(poll(&wait_for, 1, 30000), 1) << "alpha was never asked for its set";
  // ~1200 chunks a second here (350 in 300 ms): after 1 s some of the 10000
  // have arrived even on a loaded machine, and most have not.
  std::this_thread::sleep_for(1s);
  kill(child, SIGKILL);
  int status = 0;
  waitpid(child, &status, 0);
  reap.reaped = true;
  close(asked[0]);
  EXPECT_TRUE(WIFSIGNALED(status)) << "the peer was not killed (it exited " << status << ")";

  // FleetSync's attempt ends (failed, or adopted something)...
  ASSERT_TRUE(eventually([&] { return has(wpca::nodes::SyncEvent::Kind::Failed) || has(wpca::nodes::SyncEvent::Kind::Synced); }, 20s))
      << "the sync of alpha never ended";
  ASSERT_TRUE(eventually([&] { return !peer(**bravo, "alpha")->alive; }, 5s)) << "the fleet never reported alpha gone";
  ASSERT_TRUE(eventually([&] { return has(wpca::nodes::SyncEvent::Kind::Outage); }, 5s)) << "FleetSync never saw alpha's outage";
  const auto statuses = (*sync)->status();
  sync->reset();
  // ...and nothing is adopted: bravo's store is as it was, belief for
  // belief, and FleetSync counts no sync, nothing added or merged.
  EXPECT_TRUE((*store)->snapshot() == before) << "bravo's store changed: " << (*store)->snapshot().size() << " beliefs, " << before.size()
                                                << " before";
  EXPECT_TRUE((*store)->state() == state_before);
  EXPECT_TRUE((*store)->failure().empty()) << (*store)->failure();
  EXPECT_FALSE(has(wpca::nodes::SyncEvent::Kind::Synced)) << "a set from a killed peer was adopted";
  ASSERT_EQ(statuses.size(), 1u);
  EXPECT_EQ(statuses[0].peer, "alpha");
  EXPECT_EQ(statuses[0].syncs, 0u);
  EXPECT_EQ(statuses[0].failures, 1u);
  EXPECT_EQ(statuses[0].added + statuses[0].merged, 0u);
  // Reported: the sync failed because alpha stopped sending mid-transfer
  // (some chunks of the set, not all).
  std::string failed;
  {
    std::scoped_lock lock(mutex);
    for (const auto& e : events)
      if (e.kind == wpca::nodes::SyncEvent::Kind::Failed) failed = e.detail;
  }
  EXPECT_NE(failed.find("'alpha' stopped sending"), std::string::npos) << failed;
  unsigned long got = 0, of = 0;
  const auto after = failed.find(" after ");
  ASSERT_NE(after, std::string::npos) << failed;
  ASSERT_EQ(std::sscanf(failed.c_str() + after, " after %lu chunk(s) of %lu", &got, &of), 2) << failed;
  EXPECT_GT(got, 0u) << "killed before it sent anything: " << failed;
  EXPECT_LT(got, of) << "the transfer had completed: " << failed;
  // Issue 22 §5: the sync noticed the outage only when its blocked fetch
  // failed, yet reports the fleet layer's figure, not its own later one.
  {
    std::scoped_lock lock(mutex);
    std::string gone, outage;
    for (const auto& e : fleet_events)
      if (e.kind == wpca::nodes::FleetEvent::Kind::Gone && e.robot == "alpha") gone = e.detail;
    for (const auto& e : events)
      if (e.kind == wpca::nodes::SyncEvent::Kind::Outage) outage = e.detail;
    ASSERT_FALSE(gone.empty()) << "the fleet layer reported no outage of alpha";
    EXPECT_EQ(outage, gone) << "the sync and the fleet layer disagree about alpha's outage";
  }

  // The control: the chunks that did arrive, adopted, would have shown: the
  // first ten of alpha's planes are each added or merged into bravo's, and
  // the store differs (the store and the check see an adoption when there is one).
  const auto alphas = planes(10, "alpha");
  wpca::beliefs::Adoption how;
  how.source_robot = "alpha";
  auto partial = (*store)->adopt(alphas, how);
  ASSERT_TRUE(partial) << partial.error().message;
  EXPECT_EQ(partial->added + partial->merged, 10u);
  EXPECT_FALSE((*store)->snapshot() == before);
}

// Issue 22 §1: a sync set to fetch without images (with_images false) gets
// a real store's world frame image (belief 11) without its pixels; that must not
// fail the whole set. alpha serves the store a real `wpca run
// examples/plans/find_world_frame.wp` wrote (tests/beliefs/data: 114 beliefs,
// an 8 x 6 world frame image); bravo's FleetSync adopts it.
TEST(Fleet, AStoreFromARealRunSyncsAlthoughItsImagesAreNotFetched) {
  constexpr int kDomain = 186;
  auto loaded = real_store("fleet_real_alpha");
  ASSERT_TRUE(loaded) << loaded.error().message;
  ASSERT_TRUE(loaded->state.world_frame_known);
  const auto* image = [&]() -> const wpca::beliefs::Belief* {
    for (const auto& b : loaded->beliefs)
      if (b.id == 11 && b.type == wpca::beliefs::BeliefType::Image2) return &b;
    return nullptr;
  }();
  ASSERT_NE(image, nullptr);
  ASSERT_EQ(image->image.size(), image->as<wpca::beliefs::Image2Value>().rgb_bytes());
  ASSERT_GT(image->image.size(), 0u) << "the fixture's world frame image has pixels: the server strips them";
  std::size_t planes_served = 0;
  for (const auto& b : loaded->beliefs) planes_served += b.type == wpca::beliefs::BeliefType::Plane && b.frame == wpca::beliefs::Frame::World;
  ASSERT_GT(planes_served, 0u);

  // The peer is the robot that wrote the store (its beliefs name it).
  const std::string peer_name = loaded->robot;
  ASSERT_FALSE(peer_name.empty());
  const std::vector<wpca::beliefs::Belief> served = loaded->beliefs;
  auto alpha = FleetNode::start({kDomain, peer_name}, fast_options(),
                                [&](const std::string&) -> wpca::Expected<std::vector<wpca::beliefs::Belief>> { return served; });
  ASSERT_TRUE(alpha) << alpha.error().message;
  wpca::nodes::RobotState s;
  s.world_frame_known = true;
  s.belief_count = served.size();
  (*alpha)->update(s);

  auto store = wpca::nodes::BeliefsNode::start({kDomain, "bravo"}, bravo_store(), nullptr);
  ASSERT_TRUE(store) << store.error().message;
  auto bravo = FleetNode::start({kDomain, "bravo"}, fast_options());
  ASSERT_TRUE(bravo) << bravo.error().message;
  std::mutex mutex;
  std::vector<wpca::nodes::SyncEvent> events;
  wpca::nodes::SyncOptions so;
  so.fetch.with_images = false;  // the images stay with the peer
  auto sync = wpca::nodes::FleetSync::start(**bravo, **store, so, [&](const wpca::nodes::SyncEvent& e) {
    std::scoped_lock lock(mutex);
    events.push_back(e);
  });
  ASSERT_TRUE(sync) << sync.error().message;
  auto first = [&](wpca::nodes::SyncEvent::Kind kind) -> std::optional<wpca::nodes::SyncEvent> {
    std::scoped_lock lock(mutex);
    for (const auto& e : events)
      if (e.kind == kind && e.peer == peer_name) return e;
    return std::nullopt;
  };
  ASSERT_TRUE(eventually([&] { return first(wpca::nodes::SyncEvent::Kind::Synced) || first(wpca::nodes::SyncEvent::Kind::Failed); }, 30s))
      << "the sync of " << peer_name << " never ended";
  sync->reset();
  const auto failed = first(wpca::nodes::SyncEvent::Kind::Failed);
  ASSERT_FALSE(failed) << "the real store's set was rejected: " << failed->detail;
  const auto synced = first(wpca::nodes::SyncEvent::Kind::Synced);
  ASSERT_TRUE(synced);
  EXPECT_EQ(synced->received, served.size());
  EXPECT_GE(synced->added + synced->merged, planes_served) << synced->detail;
  EXPECT_NE(synced->detail.find("1 image(s) not fetched"), std::string::npos) << synced->detail;
  std::size_t adopted_planes = 0;
  for (const auto& b : (*store)->snapshot())
    adopted_planes += b.type == wpca::beliefs::BeliefType::Plane && b.source_robot == peer_name;
  EXPECT_GT(adopted_planes, 0u) << "no plane of alpha's store reached bravo's";
}

// Issue 22 §1: the sync takes the images of a real store, once per image
// revision. bravo syncs with alpha's store (from a real run) every 300 ms:
// the first fetch carries belief 11's pixels, the next ones do not (bravo
// names the revision it holds) and the set still arrives whole; once alpha's
// world-frame image changes (a new revision), the next fetch carries it again.
TEST(Fleet, TheSyncFetchesAnImageOncePerRevision) {
  constexpr int kDomain = 194;
  auto loaded = real_store("fleet_real_images");
  ASSERT_TRUE(loaded) << loaded.error().message;
  const std::string peer_name = loaded->robot;
  std::mutex served_mutex;
  std::vector<wpca::beliefs::Belief> served = loaded->beliefs;
  auto image_of = [](std::vector<wpca::beliefs::Belief>& set) -> wpca::beliefs::Belief* {
    for (auto& b : set)
      if (b.id == 11 && b.type == wpca::beliefs::BeliefType::Image2) return &b;
    return nullptr;
  };
  ASSERT_NE(image_of(served), nullptr);
  const std::size_t image_bytes = image_of(served)->image.size();
  ASSERT_GT(image_bytes, 0u);
  auto alpha = FleetNode::start({kDomain, peer_name}, fast_options(), [&](const std::string&) -> wpca::Expected<std::vector<wpca::beliefs::Belief>> {
    std::scoped_lock lock(served_mutex);
    return served;
  });
  ASSERT_TRUE(alpha) << alpha.error().message;
  wpca::nodes::RobotState s;
  s.world_frame_known = true;
  s.belief_count = served.size();
  (*alpha)->update(s);

  auto store = wpca::nodes::BeliefsNode::start({kDomain, "bravo"}, bravo_store(), nullptr);
  ASSERT_TRUE(store) << store.error().message;
  auto bravo = FleetNode::start({kDomain, "bravo"}, fast_options());
  ASSERT_TRUE(bravo) << bravo.error().message;
  std::mutex mutex;
  std::vector<wpca::nodes::SyncEvent> events;
  wpca::nodes::SyncOptions so;
  ASSERT_TRUE(so.fetch.with_images) << "the sync takes images by default";
  so.period = 300ms;
  auto sync = wpca::nodes::FleetSync::start(**bravo, **store, so, [&](const wpca::nodes::SyncEvent& e) {
    std::scoped_lock lock(mutex);
    events.push_back(e);
  });
  ASSERT_TRUE(sync) << sync.error().message;
  auto synced = [&](wpca::nodes::SyncEvent::Kind kind = wpca::nodes::SyncEvent::Kind::Synced) {
    std::scoped_lock lock(mutex);
    std::vector<wpca::nodes::SyncEvent> out;
    for (const auto& e : events)
      if (e.kind == kind && e.peer == peer_name) out.push_back(e);
    return out;
  };
  ASSERT_TRUE(eventually([&] { return synced().size() >= 4; }, 30s)) << "fewer than 4 syncs of " << peer_name;
  ASSERT_TRUE(synced(wpca::nodes::SyncEvent::Kind::Failed).empty()) << synced(wpca::nodes::SyncEvent::Kind::Failed).front().detail;
  {
    const auto done = synced();
    EXPECT_EQ(done[0].images_received, 1u) << done[0].detail;
    EXPECT_EQ(done[0].images_reused, 0u) << done[0].detail;
    for (std::size_t i = 1; i < done.size(); ++i) {
      EXPECT_EQ(done[i].images_received, 0u) << "sync " << i << " fetched the same image again: " << done[i].detail;
      EXPECT_EQ(done[i].images_reused, 1u) << "sync " << i << ": " << done[i].detail;
      EXPECT_EQ(done[i].received, served.size()) << "sync " << i << " lost beliefs: " << done[i].detail;
    }
  }
  // alpha's world-frame image changes (a world frame found again): a new revision.
  std::size_t before = 0;
  {
    std::scoped_lock lock(served_mutex);
    wpca::beliefs::Belief* image = image_of(served);
    for (auto& px : image->image) px = static_cast<std::uint8_t>(255 - px);
    ++image->revision;
    before = synced().size();
  }
  ASSERT_TRUE(eventually([&] { return synced().size() >= before + 3; }, 30s));
  sync->reset();
  const auto done = synced();
  std::size_t fetched_again = 0;
  for (std::size_t i = before; i < done.size(); ++i) fetched_again += done[i].images_received;
  // (A sync in flight at the change carries the old image; the revision is
  // read under the same lock, so every fetch of the new one comes after `before`.)
  EXPECT_EQ(fetched_again, 1u) << "the new revision crossed the wire " << fetched_again << " time(s)";
  EXPECT_EQ(done.back().images_received, 0u) << done.back().detail;
  EXPECT_EQ(done.back().images_reused, 1u) << done.back().detail;
  EXPECT_NE(done.front().detail.find("1 image(s) fetched"), std::string::npos) << done.front().detail;
  EXPECT_NE(done.back().detail.find("1 image(s) held from before"), std::string::npos) << done.back().detail;
  // Bytes on the wire: the same beliefs each time, the pixels only in the first.
  EXPECT_EQ(done[0].bytes, done[1].bytes + image_bytes);
}

// A Kinect v2 world-frame image (512 x 424 RGB, 651,264 bytes) travels in
// slices of 64 KiB, each a chunk of its own after the beliefs, so that a slow
// link makes progress chunk by chunk; it arrives byte for byte.
TEST(Fleet, AFullSizeImageTravelsInSlicesAndArrivesWhole) {
  constexpr int kDomain = 201;
  auto loaded = real_store("fleet_full_image");
  ASSERT_TRUE(loaded) << loaded.error().message;
  std::vector<wpca::beliefs::Belief> served = loaded->beliefs;
  std::vector<std::uint8_t> pixels;
  for (auto& b : served) {
    if (b.id != 11 || b.type != wpca::beliefs::BeliefType::Image2) continue;
    auto v = b.as<wpca::beliefs::Image2Value>();
    v.width = 512;
    v.height = 424;
    b.set(v);
    std::mt19937 noise(7);
    pixels.resize(v.rgb_bytes());
    for (auto& px : pixels) px = static_cast<std::uint8_t>(noise());
    b.image = pixels;
  }
  ASSERT_EQ(pixels.size(), 651264u);
  auto alpha = FleetNode::start({kDomain, loaded->robot}, fast_options(),
                                [&](const std::string&) -> wpca::Expected<std::vector<wpca::beliefs::Belief>> { return served; });
  ASSERT_TRUE(alpha) << alpha.error().message;
  auto bravo = FleetNode::start({kDomain, "bravo"}, fast_options());
  ASSERT_TRUE(bravo) << bravo.error().message;
  ASSERT_TRUE(eventually([&] { return peer(**bravo, loaded->robot).has_value(); }));
  wpca::nodes::FetchOptions f;
  f.beliefs_per_chunk = 50;
  auto set = (*bravo)->fetch(loaded->robot, f);
  ASSERT_TRUE(set) << set.error().message;
  const std::size_t belief_chunks = (served.size() + 49) / 50, slices = (pixels.size() + 65535) / 65536;
  EXPECT_EQ(set->chunks, belief_chunks + slices);
  EXPECT_EQ(set->images_received, 1u);
  ASSERT_EQ(set->beliefs.size(), served.size());
  const wpca::beliefs::Belief* image = nullptr;
  for (const auto& b : set->beliefs)
    if (b.id == 11) image = &b;
  ASSERT_NE(image, nullptr);
  EXPECT_TRUE(image->image == pixels) << "the image arrived changed (" << image->image.size() << " bytes)";
  EXPECT_GE(set->bytes, pixels.size());
}

TEST(Fleet, WithTheDiscoveryServerRobotsFindEachOtherOnlyThroughIt) {
  constexpr int kDomain = 167;
  // Clients of a server that is not running yet discover nobody: multicast is off.
  ASSERT_TRUE(wpca::nodes::use_discovery_server("127.0.0.1:11967"));
  auto alpha = FleetNode::start({kDomain, "alpha"}, fast_options());
  auto bravo = FleetNode::start({kDomain, "bravo"}, fast_options());
  ASSERT_TRUE(alpha && bravo);
  std::this_thread::sleep_for(1500ms);
  EXPECT_TRUE((*alpha)->peers().empty()) << "discovered a peer without the Discovery Server";
  // Once the server runs, the clients (which retry) register and meet.
  auto server = wpca::nodes::DiscoveryServer::start("127.0.0.1:11967");
  ASSERT_TRUE(server) << server.error().message;
  EXPECT_TRUE(eventually([&] { return peer(**alpha, "bravo").has_value() && peer(**bravo, "alpha").has_value(); }, 20s));
  EXPECT_GE((*server)->clients(), 2u);
  wpca::dds::set_discovery({});
}

TEST(Fleet, DiscoveryServerAddressesAreChecked) {
  EXPECT_FALSE(wpca::nodes::use_discovery_server("localhost:99999"));
  EXPECT_FALSE(wpca::nodes::use_discovery_server(":11811"));
  auto bad_host = wpca::nodes::use_discovery_server("not-an-ip");
  ASSERT_FALSE(bad_host);
  EXPECT_NE(bad_host.error().message.find("IPv4"), std::string::npos) << bad_host.error().message;
  auto ok = wpca::nodes::use_discovery_server("10.0.0.7");
  ASSERT_TRUE(ok);
  EXPECT_EQ(*ok, "10.0.0.7:11811");
  wpca::dds::set_discovery({});
}

TEST(Fleet, RobotIdsThatCannotNameAPartitionAreRefused) {
  auto star = FleetNode::start({168, "robot*"}, fast_options());
  ASSERT_FALSE(star);
  EXPECT_NE(star.error().message.find("robot*"), std::string::npos);
  EXPECT_FALSE(FleetNode::start({168, std::string(64, 'a')}, fast_options()));
}

}  // namespace
