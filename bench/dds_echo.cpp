// dds_echo -- the raw responder of bench/dds_roundtrip_bench: answers every
// ShapeQueryRequest on wpca/query_requests with one ShapeQueryReply built
// once (only client and request_id change); no query is parsed, no store is
// searched. It is the floor under the belief store's query path.
//
//   dds_echo [--domain N] [--beliefs N | --reply FILE]
//
// --beliefs N: N made-up corner beliefs (default 8). --reply FILE: the reply
// read from FILE, a CDR-serialized ShapeQueryReply (what the bench captured
// from the real store), so that both rows carry the same bytes.
//
// Prints "dds_echo: ready" once its entities exist; SIGINT or SIGTERM ends it
// (the participant is deleted).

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

#include <fastdds/rtps/common/SerializedPayload.h>

#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace fdds = eprosima::fastdds::dds;
using namespace wpca::msg;

namespace {

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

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

// N corner-sized beliefs: a typical reply to "e wr [R x R] wr Z3".
std::vector<Belief> beliefs(unsigned count) {
  std::vector<Belief> result(count);
  for (unsigned i = 0; i < count; ++i) {
    Belief& belief = result[i];
    belief.robot("echo");
    belief.id(100 + i);
    belief.type(BELIEF_CORNER);
    belief.name("corner_" + std::to_string(i));
    belief.value({1.0 * i, 2.0, 0.0, 1.0});
    belief.uncertainty({0.0004, 0.0004, 0.0004});
    belief.wp("e{at:(" + std::to_string(i) + ", 2, 0)} wr [R x R] wr Z3");
    belief.source_robot("echo");
    belief.revision(1);
    belief.observations(1);
    belief.frame(FRAME_WORLD);
  }
  return result;
}

// The reply in `path`: CDR bytes of a ShapeQueryReply, as the bench wrote them.
ShapeQueryReply read_reply(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  const std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (!in || bytes.empty()) throw std::runtime_error("cannot read the reply file " + path);
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(bytes.size()));
  std::memcpy(payload.data, bytes.data(), bytes.size());
  payload.length = static_cast<std::uint32_t>(bytes.size());
  ShapeQueryReply reply;
  ShapeQueryReplyPubSubType type;
  if (!type.deserialize(&payload, &reply)) throw std::runtime_error(path + " is not a serialized ShapeQueryReply");
  return reply;
}

}  // namespace

int main(int argc, char** argv) {
  int domain = 0;
  unsigned belief_count = 8;
  std::string reply_file;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--domain") == 0 && i + 1 < argc) {
      domain = std::atoi(argv[++i]);
    } else if (std::strcmp(argv[i], "--beliefs") == 0 && i + 1 < argc) {
      belief_count = static_cast<unsigned>(std::atoi(argv[++i]));
    } else if (std::strcmp(argv[i], "--reply") == 0 && i + 1 < argc) {
      reply_file = argv[++i];
    } else {
      std::fprintf(stderr, "usage: dds_echo [--domain N] [--beliefs N | --reply FILE]\n");
      return 2;
    }
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  const char* qos_env = std::getenv(wpca::dds::kQosFileEnv);
  try {
    auto* factory = fdds::DomainParticipantFactory::get_instance();
    factory->load_profiles();
    const std::string qos_file = qos_env != nullptr ? qos_env : WPCA_QOS_FILE;
    if (factory->load_XML_profiles_file(qos_file) != ReturnCode_t::RETCODE_OK)
      throw std::runtime_error("cannot load the QoS profiles " + qos_file);
    std::unique_ptr<fdds::DomainParticipant, ParticipantDeleter> participant(
        ensure(factory->create_participant(domain, fdds::PARTICIPANT_QOS_DEFAULT), "participant"));
    fdds::TypeSupport(new ShapeQueryRequestPubSubType()).register_type(participant.get());
    fdds::TypeSupport(new ShapeQueryReplyPubSubType()).register_type(participant.get());
    using wpca::dds::kQueryReplies;
    using wpca::dds::kQueryRequests;
    auto* requests = ensure(participant->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT), "subscriber")
                         ->create_datareader_with_profile(
                             ensure(participant->create_topic(kQueryRequests.name, kQueryRequests.type,
                                                              fdds::TOPIC_QOS_DEFAULT),
                                    "request topic"),
                             kQueryRequests.profile);
    // Written where a store writes its replies: its robot's partition (idl/README.md).
    fdds::PublisherQos in_own_partition = fdds::PUBLISHER_QOS_DEFAULT;
    in_own_partition.partition().push_back("wpca/echo");
    auto* replies = ensure(participant->create_publisher(in_own_partition), "publisher")
                        ->create_datawriter_with_profile(
                            ensure(participant->create_topic(kQueryReplies.name, kQueryReplies.type,
                                                             fdds::TOPIC_QOS_DEFAULT),
                                   "reply topic"),
                            kQueryReplies.profile);
    ensure(requests, "request reader");
    ensure(replies, "reply writer");

    ShapeQueryReply reply;
    if (!reply_file.empty()) {
      reply = read_reply(reply_file);
    } else {
      reply.robot("echo");
      reply.error(QUERY_OK);
      reply.total_matches(belief_count);
      reply.matches(beliefs(belief_count));
    }
    std::printf("dds_echo: ready on domain %d, %zu beliefs per reply\n", domain, reply.matches().size());
    std::fflush(stdout);

    ShapeQueryRequest request;
    fdds::SampleInfo info;
    while (g_stop == 0) {
      requests->wait_for_unread_message(eprosima::fastrtps::Duration_t(0.2));
      while (requests->take_next_sample(&request, &info) == ReturnCode_t::RETCODE_OK) {
        if (!info.valid_data) continue;
        reply.client(request.client());
        reply.request_id(request.request_id());
        replies->write(&reply);
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "dds_echo: %s\n", e.what());
    return 1;
  }
  return 0;
}
