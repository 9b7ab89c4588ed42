// fake_store -- a stand-in belief store for the query clients' tests.
//
// Answers every ShapeQueryRequest with the same three beliefs (two corners and
// a wall), or QUERY_SYNTAX when the query contains "(((", or
// QUERY_UNKNOWN_ROBOT when it names a robot other than "fake"; publishes the
// three beliefs on wpca/beliefs. Prints "fake_store: ready" once its entities
// exist; SIGINT or SIGTERM ends it cleanly (the participant is deleted).
//
//   fake_store [--domain N]
//
// The real store replaces it in tests/clients/clients_test.sh (STORE_CMD).

#include "wpca/dds/topics.hpp"
#include "wpca/msg/wpca.h"
#include "wpca/msg/wpcaPubSubTypes.h"

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace fdds = eprosima::fastdds::dds;
using namespace wpca::msg;

namespace {

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

constexpr const char* kRobot = "fake";

struct ParticipantDeleter {
  void operator()(fdds::DomainParticipant* participant) const {
    participant->delete_contained_entities();
    fdds::DomainParticipantFactory::get_instance()->delete_participant(participant);
  }
};

template <typename T>
T* ensure(T* entity, const char* what) {
  if (entity == nullptr) throw std::runtime_error(std::string("cannot create the ") + what);
  return entity;
}

Belief make_belief(unsigned id, BeliefType type, const char* name, std::vector<double> value,
                   std::vector<double> uncertainty, const char* wp) {
  Belief belief;
  belief.robot(kRobot);
  belief.id(id);
  belief.type(type);
  belief.name(name);
  belief.value(std::move(value));
  belief.uncertainty(std::move(uncertainty));
  belief.wp(wp);
  belief.source_robot(kRobot);
  belief.revision(1);
  belief.observations(3);
  belief.frame(FRAME_WORLD);
  return belief;
}

std::vector<Belief> fixed_beliefs() {
  return {
      make_belief(21, BELIEF_CORNER, "corner_a", {0.0, 0.0, 0.0, 1.0}, {0.0004, 0.0004, 0.0004},
                  "e{at:(0, 0, 0)} wr [R x R] wr Z3"),
      make_belief(22, BELIEF_CORNER, "corner_b", {5.0, 0.0, 0.0, 1.0}, {0.0009, 0.0009, 0.0009},
                  "e{at:(5, 0, 0)} wr [R x R] wr Z3"),
      make_belief(31, BELIEF_PLANE, "wall_north", {0.0, -1.0, 0.0, 4.0, 2.5, 4.0, 1.25, 12.5}, {0.0001},
                  "e wr R2{normal:(0, -1, 0), offset:4 m}"),
  };
}

class FakeStore {
 public:
  FakeStore(int domain, const std::string& qos_file) : beliefs_(fixed_beliefs()) {
    auto* factory = fdds::DomainParticipantFactory::get_instance();
    factory->load_profiles();
    if (factory->load_XML_profiles_file(qos_file) != ReturnCode_t::RETCODE_OK)
      throw std::runtime_error("cannot load the QoS profiles " + qos_file);
    participant_.reset(ensure(factory->create_participant(domain, fdds::PARTICIPANT_QOS_DEFAULT), "participant"));
    fdds::TypeSupport(new ShapeQueryRequestPubSubType()).register_type(participant_.get());
    fdds::TypeSupport(new ShapeQueryReplyPubSubType()).register_type(participant_.get());
    fdds::TypeSupport(new BeliefPubSubType()).register_type(participant_.get());
    auto* publisher = ensure(participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT), "publisher");
    auto* subscriber = ensure(participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT), "subscriber");
    const auto topic = [&](const wpca::dds::TopicSpec& spec) {
      return ensure(participant_->create_topic(spec.name, spec.type, fdds::TOPIC_QOS_DEFAULT), spec.name);
    };
    using namespace wpca::dds;
    requests_ = ensure(subscriber->create_datareader_with_profile(topic(kQueryRequests), kQueryRequests.profile),
                       "request reader");
    replies_ = ensure(publisher->create_datawriter_with_profile(topic(kQueryReplies), kQueryReplies.profile),
                      "reply writer");
    beliefs_writer_ =
        ensure(publisher->create_datawriter_with_profile(topic(kBeliefs), kBeliefs.profile), "belief writer");
    for (Belief& belief : beliefs_) beliefs_writer_->write(&belief);
  }

  // Answers requests until a signal arrives.
  void run() {
    ShapeQueryRequest request;
    fdds::SampleInfo info;
    while (g_stop == 0) {
      requests_->wait_for_unread_message(eprosima::fastrtps::Duration_t(0.2));
      while (requests_->take_next_sample(&request, &info) == ReturnCode_t::RETCODE_OK) {
        if (!info.valid_data) continue;
        ShapeQueryReply reply = answer(request);
        replies_->write(&reply);
      }
    }
  }

 private:
  ShapeQueryReply answer(const ShapeQueryRequest& request) const {
    ShapeQueryReply reply;
    reply.client(request.client());
    reply.request_id(request.request_id());
    reply.robot(kRobot);
    const std::string query = request.query().to_string();
    if (query.find("(((") != std::string::npos) {
      reply.error(QUERY_SYNTAX);
      reply.error_message("1:1: error: unexpected '(' (fake_store rejects \"(((\")");
    } else if (request.robot().size() != 0 && request.robot() != kRobot) {
      reply.error(QUERY_UNKNOWN_ROBOT);
      reply.error_message("no robot '" + request.robot().to_string() + "' here (fake_store serves 'fake')");
    } else {
      reply.error(QUERY_OK);
      reply.total_matches(static_cast<uint32_t>(beliefs_.size()));
      std::size_t count = beliefs_.size();
      if (request.max_results() != 0 && request.max_results() < count) count = request.max_results();
      reply.matches(std::vector<Belief>(beliefs_.begin(), beliefs_.begin() + static_cast<std::ptrdiff_t>(count)));
    }
    return reply;
  }

  std::vector<Belief> beliefs_;
  std::unique_ptr<fdds::DomainParticipant, ParticipantDeleter> participant_;
  fdds::DataReader* requests_ = nullptr;
  fdds::DataWriter* replies_ = nullptr;
  fdds::DataWriter* beliefs_writer_ = nullptr;
};

}  // namespace

int main(int argc, char** argv) {
  int domain = 0;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--domain") == 0 && i + 1 < argc) {
      domain = std::atoi(argv[++i]);
    } else {
      std::fprintf(stderr, "usage: fake_store [--domain N]\n");
      return 2;
    }
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  const char* qos_env = std::getenv(wpca::dds::kQosFileEnv);
  try {
    FakeStore store(domain, qos_env != nullptr ? qos_env : WPCA_QOS_FILE);
    std::printf("fake_store: ready on domain %d\n", domain);
    std::fflush(stdout);
    store.run();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fake_store: %s\n", e.what());
    return 1;
  }
  std::printf("fake_store: stopped\n");
  return 0;
}
