// Query replies are bound to their writer (issue 22 §3): a store of robot R
// answers in R's partition wpca/R, and a client keeps a reply only if the
// robot it names is the robot of the partition its writer writes in. A
// participant posing as another robot's store, a plain writer in wpca/alpha
// (or in the wildcard wpca/*) writing replies that say 'bravo', is dropped
// and logged, and the client waits on for bravo's own reply. Under DDS
// Security alpha's certificate cannot even write replies in wpca/bravo.
// Each test has its own DDS domain id (rule 6): 188, 189.
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <filesystem>
#include <functional>
#include <future>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>
#include <thread>
#include <vector>

#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <spdlog/sinks/ostream_sink.h>
#include <spdlog/spdlog.h>

#include "wpca/beliefs/persistence.hpp"
#include "wpca/beliefs/store.hpp"
#include "wpca/dds/participant.hpp"
#include "wpca/msg/wpcaPubSubTypes.h"
#include "wpca/nodes/beliefs_node.hpp"
#include "wpca/nodes/query_client.hpp"
#include "wpca/security/fleet_pki.hpp"

namespace {

using namespace std::chrono_literals;
namespace fdds = eprosima::fastdds::dds;
namespace fs = std::filesystem;

constexpr std::uint32_t kForgedTotal = 999;  // what the impostor claims bravo's store holds

// Every log line while it lives (spdlog's default logger).
class LogCapture {
 public:
  LogCapture() : sink_(std::make_shared<spdlog::sinks::ostream_sink_mt>(text_)) { spdlog::default_logger()->sinks().push_back(sink_); }
  ~LogCapture() {
    auto& sinks = spdlog::default_logger()->sinks();
    sinks.erase(std::remove(sinks.begin(), sinks.end(), sink_), sinks.end());
  }
  LogCapture(const LogCapture&) = delete;
  LogCapture& operator=(const LogCapture&) = delete;
  std::string text() {
    sink_->flush();
    return text_.str();
  }

 private:
  std::ostringstream text_;
  std::shared_ptr<spdlog::sinks::ostream_sink_mt> sink_;
};

// A participant of robot `robot` that answers every query request with a made-up
// reply claiming to be robot 'bravo''s store: with its robot's writer (in wpca/<robot>)
// and with a plain Fast DDS writer of each partition in `extra_partitions` it may create.
class Impostor {
 public:
  Impostor(int domain, const std::string& robot, const std::vector<std::string>& extra_partitions) {
    auto p = wpca::dds::Participant::create(domain, "impostor-" + robot, {robot});
    if (!p) throw std::runtime_error(p.error().message);
    participant_ = std::move(*p);
    auto requests = participant_->reader<wpca::msg::ShapeQueryRequestPubSubType>(wpca::dds::kQueryRequests);
    auto own = participant_->writer<wpca::msg::ShapeQueryReplyPubSubType>(wpca::dds::kQueryReplies);
    if (!requests || !own) throw std::runtime_error("the impostor has no request reader or reply writer");
    requests_ = *requests;
    writers_.push_back(*own);
    auto* topic = dynamic_cast<fdds::Topic*>(participant_->get()->lookup_topicdescription(wpca::dds::kQueryReplies.name));
    for (const auto& partition : extra_partitions) {
      fdds::PublisherQos qos = fdds::PUBLISHER_QOS_DEFAULT;
      if (!partition.empty()) qos.partition().push_back(partition.c_str());
      fdds::Publisher* publisher = participant_->get()->create_publisher(qos);
      fdds::DataWriter* w = publisher && topic ? publisher->create_datawriter_with_profile(topic, wpca::dds::kQueryReplies.profile) : nullptr;
      refused_[partition] = w == nullptr;
      if (w) writers_.push_back(w);
      if (publisher) publishers_.push_back(publisher);
    }
    thread_ = std::thread([this] { run(); });
  }
  ~Impostor() {
    stop_ = true;
    thread_.join();
    for (auto* publisher : publishers_) {
      publisher->delete_contained_entities();
      participant_->get()->delete_publisher(publisher);
    }
  }
  Impostor(const Impostor&) = delete;
  Impostor& operator=(const Impostor&) = delete;
  // Access control refused the writer of that partition.
  bool refused(const std::string& partition) const { return refused_.at(partition); }
  int forged() const { return forged_; }

 private:
  void run() {
    while (!stop_) {
      if (!requests_->wait_for_unread_message(eprosima::fastrtps::Duration_t(0, 20'000'000))) continue;
      wpca::msg::ShapeQueryRequest request;
      fdds::SampleInfo info;
      while (requests_->take_next_sample(&request, &info) == ReturnCode_t::RETCODE_OK) {
        if (!info.valid_data) continue;
        wpca::msg::ShapeQueryReply reply;
        reply.client(request.client());
        reply.request_id(request.request_id());
        reply.robot("bravo");
        reply.error(wpca::msg::QUERY_OK);
        reply.total_matches(kForgedTotal);
        for (auto* w : writers_) w->write(&reply);
        ++forged_;
      }
    }
  }

  std::unique_ptr<wpca::dds::Participant> participant_;
  fdds::DataReader* requests_ = nullptr;
  std::vector<fdds::DataWriter*> writers_;
  std::vector<fdds::Publisher*> publishers_;
  std::map<std::string, bool> refused_;
  std::atomic<int> forged_{0};
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

std::unique_ptr<wpca::beliefs::BeliefStore> store_of(const std::string& robot) { return std::make_unique<wpca::beliefs::BeliefStore>(robot); }

// With only the impostor, then with bravo's store started while the client
// waits: the forged replies are dropped (logged) and bravo's own one is returned.
void expect_forgeries_dropped(int domain, std::unique_ptr<wpca::nodes::QueryClient>& client, const Impostor& impostor, LogCapture& log,
                              const std::function<std::unique_ptr<wpca::nodes::BeliefsNode>()>& start_bravo) {
  auto alone = client->query("*", "", 3s);
  ASSERT_FALSE(alone) << "the client took an impostor's reply: robot " << alone->robot << ", " << alone->total_matches << " matches";
  EXPECT_NE(alone.error().message.find("claimed another robot than their writer's partition"), std::string::npos) << alone.error().message;
  EXPECT_GT(impostor.forged(), 0) << "the impostor saw no request";
  EXPECT_NE(log.text().find("dropped a reply claiming robot 'bravo' from a writer in partition wpca/alpha"), std::string::npos) << log.text();

  // The client asks bravo's store; it starts a second later, and answers.
  auto asked = std::async(std::launch::async, [&] { return client->query("*", "bravo", 20s); });
  std::this_thread::sleep_for(1s);
  const std::size_t real_size = wpca::beliefs::BeliefStore("bravo").size();
  auto bravo = start_bravo();
  ASSERT_TRUE(bravo);
  auto reply = asked.get();
  ASSERT_TRUE(reply) << reply.error().message;
  EXPECT_EQ(reply->robot, "bravo");
  EXPECT_EQ(reply->total_matches, real_size) << "bravo's own store answered, not the impostor (" << kForgedTotal << ")";
  // Any store: still bravo's own reply, never the impostor's.
  for (int i = 0; i < 5; ++i) {
    auto any = client->query("*", "", 10s);
    ASSERT_TRUE(any) << any.error().message;
    EXPECT_EQ(any->robot, "bravo");
    EXPECT_EQ(any->total_matches, real_size);
  }
  (void)domain;
}

TEST(QueryReplies, AReplyClaimingAnotherRobotThanItsWritersPartitionIsDroppedAndTheClientWaitsForTheStore) {
  constexpr int kDomain = 188;
  LogCapture log;
  // Writers in wpca/alpha (alpha's own partition) and in the wildcard wpca/* (matching every robot's readers).
  Impostor impostor(kDomain, "alpha", {"wpca/*"});
  ASSERT_FALSE(impostor.refused("wpca/*")) << "without security any writer may be created";
  auto client = wpca::nodes::QueryClient::create(kDomain);
  ASSERT_TRUE(client) << client.error().message;
  expect_forgeries_dropped(kDomain, *client, impostor, log, [&]() -> std::unique_ptr<wpca::nodes::BeliefsNode> {
    auto node = wpca::nodes::BeliefsNode::start({kDomain, "bravo"}, store_of("bravo"), nullptr);
    EXPECT_TRUE(node) << (node ? "" : node.error().message);
    return node ? std::move(*node) : nullptr;
  });
  EXPECT_NE(log.text().find("dropped a reply claiming robot 'bravo' from a writer in no robot's partition"), std::string::npos)
      << "the wildcard writer's replies (it matches the reader of wpca/bravo) were not dropped: " << log.text();
}

// The files of `member` in `dir`, as `wpca --security DIR` resolves them.
wpca::dds::Security fleet_security(const fs::path& dir, std::string member = {}) {
  wpca::dds::Security s;
  s.fleet_dir = dir.string();
  s.member = std::move(member);
  s.files = [dir](const std::string& name) -> wpca::Expected<wpca::dds::SecurityFiles> {
    auto f = wpca::security::member_files(dir, name);
    if (!f) return f.error();
    return wpca::dds::SecurityFiles{f->identity_ca.string(), f->certificate.string(), f->private_key.string(), f->crl.string(),
                                    f->permissions_ca.string(), f->governance.string(), f->permissions.string()};
  };
  return s;
}

TEST(QueryReplies, UnderSecurityAlphasCertificateCannotAnswerAsBravosStore) {
  constexpr int kDomain = 189;
  const fs::path dir = fs::temp_directory_path() / ("wpca_query_ownership_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  ASSERT_TRUE(wpca::security::init_fleet(dir, {"testfleet"}));
  for (const char* name : {"alpha", "bravo"}) ASSERT_TRUE(wpca::security::add_member(dir, name, {}));
  wpca::security::IssueOptions client_kind;
  client_kind.kind = wpca::security::MemberKind::Client;
  ASSERT_TRUE(wpca::security::add_member(dir, "viewer", client_kind));
  {
    LogCapture log;
    // The client is the viewer; every other participant is its robot's member.
    wpca::dds::set_security(fleet_security(dir, "viewer"));
    auto client = wpca::nodes::QueryClient::create(kDomain);
    ASSERT_TRUE(client) << client.error().message;
    wpca::dds::set_security(fleet_security(dir));
    // alpha's certificate: replies in wpca/alpha are its own to write (and say 'bravo'); in wpca/bravo
    // access control refuses the writer. One in the default partition (where Fast DDS 2.9 may let it
    // be created) reaches no client: clients read replies in robots' partitions only.
    Impostor impostor(kDomain, "alpha", {"wpca/bravo", ""});
    EXPECT_TRUE(impostor.refused("wpca/bravo")) << "alpha's certificate may write replies in bravo's partition";
    expect_forgeries_dropped(kDomain, *client, impostor, log, [&]() -> std::unique_ptr<wpca::nodes::BeliefsNode> {
      auto node = wpca::nodes::BeliefsNode::start({kDomain, "bravo"}, store_of("bravo"), nullptr);
      EXPECT_TRUE(node) << (node ? "" : node.error().message);
      return node ? std::move(*node) : nullptr;
    });
  }
  wpca::dds::set_security(std::nullopt);
  fs::remove_all(dir);
}

}  // namespace
