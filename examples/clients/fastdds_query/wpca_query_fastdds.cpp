// wpca_query_fastdds -- ask a WPCA belief store for shapes, over Fast DDS 2.9.
//
// The example to copy when another program wants WPCA's beliefs: it uses only
// the types fastddsgen generates from idl/wpca.idl, the topic names in
// idl/include/wpca/dds/topics.hpp and Fast DDS itself (no WPCA library).
// idl/README.md describes the query protocol it follows.
//
//   wpca_query_fastdds [--domain N] [--robot R] [--timeout S] [QUERY ...]
//
// Without QUERY it asks for the corners and the walls. Exit status: 0 every
// query answered, 1 a query got an error reply, 2 no belief store answered
// within the timeout, or bad usage.
//
// Arguments are parsed by hand: four options do not justify a dependency in
// an example whose point is that it needs nothing but Fast DDS.
//
// QoS comes from config/wpca_qos.xml (profile "wpca.requests"), or the file
// named by $WPCA_QOS.
//
// Requests go out in the default partition; a store of robot R answers in its
// partition "wpca/R" (which, under DDS Security, only R may write). This
// client reads the replies of "wpca/R" with --robot R, else of "wpca/*", and
// keeps a reply only if its `robot` is the robot of the partition its writer
// writes in (the writer's partition comes from discovery); any other is
// dropped with a line on stderr and the client waits on (idl/README.md,
// "Partitions").

#include "wpca/dds/topics.hpp"
#include "wpca/msg/wpca.h"
#include "wpca/msg/wpcaPubSubTypes.h"

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace fdds = eprosima::fastdds::dds;
using wpca::msg::Belief;
using wpca::msg::ShapeQueryReply;
using wpca::msg::ShapeQueryRequest;
using Clock = std::chrono::steady_clock;

namespace {

constexpr int kExitOk = 0;
constexpr int kExitErrorReply = 1;
constexpr int kExitNoStore = 2;  // also: bad usage
constexpr double kFirstResend_s = 0.05;  // then doubling, up to 1 s
constexpr double kMaxResend_s = 1.0;

Clock::time_point seconds_from_now(double seconds) {
  return Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
}

struct Options {
  int domain = 0;
  std::string robot;  // "" = any store
  double timeout_s = 10.0;
  std::string fleet_dir;           // --security: a fleet folder (absolute)
  std::string member = "operator";  // --member
  std::vector<std::string> queries;
};

// --- the DDS side -----------------------------------------------------------

// Deleting the participant deletes its topics, readers and writers. Fast DDS
// crashes at exit if a participant is still alive, so this must run.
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

// Remote writers and the robot of the partition each writes in: exactly one
// partition "wpca/<robot>", else none (""). Fast DDS 2.9 does not implement
// DataReader::get_matched_publication_data, so this listens to discovery; a
// sample's SampleInfo::publication_handle is its writer's GUID.
class WriterPartitions : public fdds::DomainParticipantListener {
 public:
  void on_publisher_discovery(fdds::DomainParticipant*, eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override {
    const fdds::InstanceHandle_t writer(info.info.guid());
    std::lock_guard<std::mutex> lock(mutex_);
    if (info.status == eprosima::fastrtps::rtps::WriterDiscoveryInfo::REMOVED_WRITER) {
      robots_.erase(writer);
      return;
    }
    std::string robot;
    const auto names = info.info.m_qos.m_partition.names();
    const std::string prefix = wpca::dds::kPartitionPrefix;
    if (names.size() == 1 && names[0].size() > prefix.size() && names[0].compare(0, prefix.size(), prefix) == 0 &&
        names[0].find_first_of("*?[]") == std::string::npos)
      robot = names[0].substr(prefix.size());
    robots_[writer] = robot;
  }
  // "" when the writer is unknown or writes in no single robot's partition.
  // Discovery of a writer precedes its samples; allow it a moment.
  std::string robot_of(const fdds::InstanceHandle_t& writer) const {
    for (int attempt = 0; attempt < 50; ++attempt) {
      {
        std::lock_guard<std::mutex> lock(mutex_);
        const auto it = robots_.find(writer);
        if (it != robots_.end()) return it->second;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    return {};
  }

 private:
  mutable std::mutex mutex_;
  std::map<fdds::InstanceHandle_t, std::string> robots_;
};

class QueryClient {
 public:
  QueryClient(int domain, const std::string& qos_file, const std::string& fleet_dir, const std::string& member, const std::string& robot)
      : id_("fastdds-client-" + std::to_string(::getpid())) {
    auto* factory = fdds::DomainParticipantFactory::get_instance();
    factory->load_profiles();  // before anything reads a default QoS, or the XML is ignored
    if (factory->load_XML_profiles_file(qos_file) != ReturnCode_t::RETCODE_OK)
      throw std::runtime_error("cannot load the QoS profiles " + qos_file + " (set WPCA_QOS)");
    fdds::DomainParticipantQos qos = fdds::PARTICIPANT_QOS_DEFAULT;
    if (!fleet_dir.empty()) {
      // DDS Security with a member of a fleet made by `wpca fleet init` / `wpca fleet add DIR NAME --client`:
      // the files of the member, as Fast DDS's builtin plugins read them (idl/README.md, "Security").
      const std::string dir = "file://" + fleet_dir + "/", mine = dir + "members/" + member + "/";
      auto& p = qos.properties().properties();
      p.emplace_back("dds.sec.auth.plugin", "builtin.PKI-DH");
      p.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_ca", dir + "ca.pem");
      p.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_certificate", mine + "cert.pem");
      p.emplace_back("dds.sec.auth.builtin.PKI-DH.private_key", mine + "key.pem");
      p.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_crl", dir + "crl.pem");
      p.emplace_back("dds.sec.access.plugin", "builtin.Access-Permissions");
      p.emplace_back("dds.sec.access.builtin.Access-Permissions.permissions_ca", dir + "ca.pem");
      p.emplace_back("dds.sec.access.builtin.Access-Permissions.governance", dir + "governance.p7s");
      p.emplace_back("dds.sec.access.builtin.Access-Permissions.permissions", mine + "permissions.p7s");
      p.emplace_back("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
    }
    participant_.reset(ensure(factory->create_participant(domain, qos, &writers_, fdds::StatusMask::none()),
                              fleet_dir.empty() ? "participant" : "secure participant (is the member in the fleet folder, valid, not revoked?)"));

    fdds::TypeSupport request_type(new wpca::msg::ShapeQueryRequestPubSubType());
    fdds::TypeSupport reply_type(new wpca::msg::ShapeQueryReplyPubSubType());
    request_type.register_type(participant_.get());  // under its IDL name, "wpca::msg::ShapeQueryRequest"
    reply_type.register_type(participant_.get());
    const auto& requests = wpca::dds::kQueryRequests;
    const auto& replies = wpca::dds::kQueryReplies;
    auto* request_topic = ensure(
        participant_->create_topic(requests.name, requests.type, fdds::TOPIC_QOS_DEFAULT), "request topic");
    auto* reply_topic =
        ensure(participant_->create_topic(replies.name, replies.type, fdds::TOPIC_QOS_DEFAULT), "reply topic");
    auto* publisher = ensure(participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT), "publisher");
    // Replies: in the partition of the robot asked, or of every robot.
    fdds::SubscriberQos subscriber_qos = fdds::SUBSCRIBER_QOS_DEFAULT;
    subscriber_qos.partition().push_back(robot.empty() ? wpca::dds::kFleetPartition : (wpca::dds::kPartitionPrefix + robot).c_str());
    auto* subscriber = ensure(participant_->create_subscriber(subscriber_qos), "subscriber");
    writer_ = ensure(publisher->create_datawriter_with_profile(request_topic, requests.profile), "request writer");
    reader_ = ensure(subscriber->create_datareader_with_profile(reply_topic, replies.profile), "reply reader");
  }

  // The query topics are volatile: a request written before a store's reader
  // matched it is lost, and so is a reply written before our reader matched.
  // Wait for both matches.
  bool wait_for_store(double timeout_s) const {
    const auto deadline = seconds_from_now(timeout_s);
    while (Clock::now() < deadline) {
      fdds::PublicationMatchedStatus published;
      fdds::SubscriptionMatchedStatus subscribed;
      writer_->get_publication_matched_status(published);
      reader_->get_subscription_matched_status(subscribed);
      if (published.current_count > 0 && subscribed.current_count > 0) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return false;
  }

  // Writes one request and waits for its reply. Without one the request is
  // written again after 50 ms, 100 ms, ... up to every second: discovery is not
  // symmetric, and the store's reply writer may match our reader a moment
  // after our reader matched it (a reply written before is lost). The store
  // answers each copy; we keep the first.
  std::optional<ShapeQueryReply> ask(const std::string& robot, const std::string& query, double timeout_s) {
    ShapeQueryRequest request;
    request.client(id_);
    request.request_id(next_request_id_++);
    request.robot(robot);
    request.query(query);
    request.max_results(0);  // the reply's bound

    const auto deadline = seconds_from_now(timeout_s);
    auto resend_at = Clock::now();
    double resend_after_s = kFirstResend_s;
    ShapeQueryReply reply;
    fdds::SampleInfo info;
    while (Clock::now() < deadline) {
      if (Clock::now() >= resend_at) {
        writer_->write(&request);
        resend_at = seconds_from_now(resend_after_s);
        resend_after_s = std::min(2 * resend_after_s, kMaxResend_s);
      }
      reader_->wait_for_unread_message(eprosima::fastrtps::Duration_t(0.01));
      while (reader_->take_next_sample(&reply, &info) == ReturnCode_t::RETCODE_OK) {
        if (!info.valid_data || reply.client() != request.client() || reply.request_id() != request.request_id())
          continue;  // others' replies, and copies of ours already answered, are dropped
        // Bound to its writer: the robot it names is the robot of the writer's partition.
        const std::string writer_robot = writers_.robot_of(info.publication_handle);
        if (writer_robot.empty() || writer_robot != reply.robot() || (!robot.empty() && reply.robot() != robot)) {
          std::fprintf(stderr, "wpca_query_fastdds: dropped a reply claiming robot '%s' from a writer in %s%s; waiting for the store's own\n",
                       reply.robot().c_str(), writer_robot.empty() ? "no robot's partition" : "partition wpca/",
                       writer_robot.c_str());
          continue;
        }
        return reply;
      }
    }
    return std::nullopt;
  }

 private:
  std::string id_;  // unique per process: the store echoes it, we keep our replies
  unsigned long long next_request_id_ = 1;
  WriterPartitions writers_;  // outlives the participant (declared before it)
  std::unique_ptr<fdds::DomainParticipant, ParticipantDeleter> participant_;
  fdds::DataWriter* writer_ = nullptr;  // owned by the participant
  fdds::DataReader* reader_ = nullptr;
};

// --- the output (wpca_query_cyclone prints the same) --------------------------

const char* type_name(wpca::msg::BeliefType type) {
  static const char* const kNames[] = {"POSE",  "VECTOR", "ACTION",     "FACT",   "IMAGE2", "PLANE",      "LINE",
                                       "POINT", "PLANE_PAIR", "CORNER", "CUBE", "WORLD_FRAME", "CYLINDER"};
  const auto i = static_cast<unsigned>(type);
  return i < sizeof kNames / sizeof kNames[0] ? kNames[i] : "?";
}

const char* error_name(wpca::msg::QueryError error) {
  static const char* const kNames[] = {"QUERY_OK",           "QUERY_SYNTAX",        "QUERY_UNKNOWN_NAME",
                                       "QUERY_UNSUPPORTED", "QUERY_UNKNOWN_ROBOT", "QUERY_TOO_LARGE"};
  const auto i = static_cast<unsigned>(error);
  return i < sizeof kNames / sizeof kNames[0] ? kNames[i] : "?";
}

// The first `shown` numbers, then "... (n)" when there are more; "-" if none.
std::string summary(const std::vector<double>& values, std::size_t shown) {
  if (values.empty()) return "-";
  std::string text;
  char number[32];
  for (std::size_t i = 0; i < values.size() && i < shown; ++i) {
    std::snprintf(number, sizeof number, "%s%.4g", i == 0 ? "" : ", ", values[i]);
    text += number;
  }
  if (values.size() > shown) {
    std::snprintf(number, sizeof number, ", ... (%zu)", values.size());
    text += number;
  }
  return text;
}

void print_reply(const ShapeQueryReply& reply) {
  std::printf("store %s: %u matches, %zu shown\n", reply.robot().c_str(), reply.total_matches(),
              reply.matches().size());
  std::printf("  %-6s %-12s %-16s %-40s %-28s %s\n", "id", "type", "name", "wp", "value", "uncertainty");
  for (const Belief& belief : reply.matches()) {
    std::printf("  %-6u %-12s %-16s %-40s %-28s %s\n", belief.id(), type_name(belief.type()), belief.name().c_str(),
                belief.wp().c_str(), summary(belief.value(), 4).c_str(), summary(belief.uncertainty(), 3).c_str());
  }
}

// --- the command line -------------------------------------------------------

int usage(const char* message) {
  if (message != nullptr) std::fprintf(stderr, "wpca_query_fastdds: %s\n", message);
  std::fprintf(stderr,
               "usage: wpca_query_fastdds [--domain N] [--robot R] [--timeout S] [--security DIR [--member NAME]] [QUERY ...]\n"
               "  --security DIR: DDS Security as member NAME (default operator) of the fleet folder DIR (wpca fleet init)\n"
               "  QUERY: a WP pattern (\"e wr [R x R] wr Z3\"), a pattern with constraints\n"
               "         (\"e wr R2 where normal perp gravity\"), a named query (\"walls\") or \"*\";\n"
               "         default: the corners and the walls\n");
  return kExitNoStore;
}

std::optional<Options> parse(int argc, char** argv) {
  Options options;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    const bool has_value = i + 1 < argc;
    char* end = nullptr;
    if (arg == "--domain" && has_value) {
      const long domain = std::strtol(argv[++i], &end, 10);
      if (*end != '\0' || domain < 0 || domain > 232) return std::nullopt;  // the RTPS port mapping's limit
      options.domain = static_cast<int>(domain);
    } else if (arg == "--security" && has_value) {
      options.fleet_dir = argv[++i];
      if (options.fleet_dir.empty() || options.fleet_dir[0] != '/') {  // file:// URIs need an absolute path
        char cwd[4096];
        if (::getcwd(cwd, sizeof cwd) != nullptr) options.fleet_dir = std::string(cwd) + "/" + options.fleet_dir;
      }
    } else if (arg == "--member" && has_value) {
      options.member = argv[++i];
    } else if (arg == "--robot" && has_value) {
      options.robot = argv[++i];
    } else if (arg == "--timeout" && has_value) {
      options.timeout_s = std::strtod(argv[++i], &end);
      if (*end != '\0' || !(options.timeout_s > 0)) return std::nullopt;
    } else if (arg.rfind("--", 0) == 0) {
      return std::nullopt;
    } else {
      options.queries.push_back(arg);
    }
  }
  if (options.queries.empty()) options.queries = {"e wr [R x R] wr Z3", "e wr R2 where normal perp gravity"};
  return options;
}

}  // namespace

int main(int argc, char** argv) {
  const std::optional<Options> options = parse(argc, argv);
  if (!options) return usage("bad arguments");
  for (const std::string& query : options->queries)
    if (query.size() > 4096) return usage("a query is longer than 4096 bytes");

  const char* qos_env = std::getenv(wpca::dds::kQosFileEnv);
  const std::string qos_file = qos_env != nullptr ? qos_env : WPCA_QOS_FILE;
  try {
    QueryClient client(options->domain, qos_file, options->fleet_dir, options->member, options->robot);
    const auto no_store = [&] {
      std::fprintf(stderr, "wpca_query_fastdds: no belief store answered on domain %d within %g s\n",
                   options->domain, options->timeout_s);
      return kExitNoStore;
    };
    if (!client.wait_for_store(options->timeout_s)) return no_store();

    int status = kExitOk;
    for (const std::string& query : options->queries) {
      std::printf("query: %s\n", query.c_str());
      const std::optional<ShapeQueryReply> reply = client.ask(options->robot, query, options->timeout_s);
      if (!reply) return no_store();
      if (reply->error() != wpca::msg::QUERY_OK) {
        std::printf("error: %s: %s\n", error_name(reply->error()), reply->error_message().c_str());
        status = kExitErrorReply;
      } else {
        print_reply(*reply);
      }
      std::fflush(stdout);
    }
    return status;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "wpca_query_fastdds: %s\n", e.what());
    return kExitNoStore;
  }
}
