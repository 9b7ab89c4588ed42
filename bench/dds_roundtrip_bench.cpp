// dds_roundtrip_bench -- round trips of the shape-query protocol over Fast DDS,
// between two processes on this machine (shared memory, the default
// transports), one request in flight at a time.
//
//   dds_roundtrip_bench [--n N] [--quick] [--domain D]
//                       [--store "CMD {domain}"] [--query Q]
//
// Row 1, the raw baseline: a ShapeQueryRequest to dds_echo (found beside this
// binary), which answers with a ShapeQueryReply of 8 beliefs built once.
// Row 2, with --store: the same requests (query Q, default "*") to the
// command CMD ("{domain}" replaced), e.g. the belief store's service; the
// real store's query path is then measured beside the raw floor, in one run.
// Each row uses measure_roundtrip(), the hook a store-side bench reuses.
//
// N defaults to 2000; --quick or WPCA_BENCH_QUICK=1 makes it 100 (the ctest
// smoke run). QoS: profile "wpca.requests" of config/wpca_qos.xml (or $WPCA_QOS).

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

#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace fdds = eprosima::fastdds::dds;
using wpca::msg::ShapeQueryReply;
using wpca::msg::ShapeQueryRequest;
using Clock = std::chrono::steady_clock;

namespace {

// Makes the next request, each with a fresh request_id.
using MakeRequest = std::function<ShapeQueryRequest()>;

// Waits for the reply to `request_id`; false after `timeout_s`.
bool take_reply(fdds::DataReader* reader, unsigned long long request_id, double timeout_s) {
  const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(timeout_s));
  ShapeQueryReply reply;
  fdds::SampleInfo info;
  while (Clock::now() < deadline) {
    while (reader->take_next_sample(&reply, &info) == ReturnCode_t::RETCODE_OK)
      if (info.valid_data && reply.request_id() == request_id) return true;
    reader->wait_for_unread_message(eprosima::fastrtps::Duration_t(0.05));
  }
  return false;
}

// Until a responder answers: both matches, then requests resent every 50 ms
// until one reply comes back (the responder's writer may match our reader a
// moment after ours matched it; replies written before that are lost).
void await_responder(fdds::DataWriter* writer, fdds::DataReader* reader, const MakeRequest& make_request,
                     double timeout_s) {
  const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(timeout_s));
  for (;;) {
    fdds::PublicationMatchedStatus published;
    fdds::SubscriptionMatchedStatus subscribed;
    writer->get_publication_matched_status(published);
    reader->get_subscription_matched_status(subscribed);
    if (published.current_count > 0 && subscribed.current_count > 0) break;
    if (Clock::now() > deadline) throw std::runtime_error("no responder matched");
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  for (;;) {
    ShapeQueryRequest request = make_request();
    writer->write(&request);
    if (take_reply(reader, request.request_id(), 0.05)) return;
    if (Clock::now() > deadline) throw std::runtime_error("the responder matched but never answered");
  }
}

}  // namespace

// The hook: n round trips, one request in flight at a time (write, then take
// the reply with the same request_id). Returns each round trip in
// microseconds. Call after the responder answered once (await_responder).
std::vector<double> measure_roundtrip(fdds::DataWriter* writer, fdds::DataReader* reader,
                                      const MakeRequest& make_request, int n) {
  std::vector<double> us;
  us.reserve(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    ShapeQueryRequest request = make_request();
    const auto start = Clock::now();
    writer->write(&request);
    if (!take_reply(reader, request.request_id(), 5.0))
      throw std::runtime_error("no reply to request " + std::to_string(request.request_id()) + " within 5 s");
    us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - start).count());
  }
  return us;
}

namespace {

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

// The requesting side: a request writer and a reply reader, profile "wpca.requests".
class Requester {
 public:
  Requester(int domain, const std::string& qos_file) {
    auto* factory = fdds::DomainParticipantFactory::get_instance();
    factory->load_profiles();
    if (factory->load_XML_profiles_file(qos_file) != ReturnCode_t::RETCODE_OK)
      throw std::runtime_error("cannot load the QoS profiles " + qos_file);
    participant_.reset(ensure(factory->create_participant(domain, fdds::PARTICIPANT_QOS_DEFAULT), "participant"));
    fdds::TypeSupport(new wpca::msg::ShapeQueryRequestPubSubType()).register_type(participant_.get());
    fdds::TypeSupport(new wpca::msg::ShapeQueryReplyPubSubType()).register_type(participant_.get());
    using wpca::dds::kQueryReplies;
    using wpca::dds::kQueryRequests;
    auto* request_topic = ensure(
        participant_->create_topic(kQueryRequests.name, kQueryRequests.type, fdds::TOPIC_QOS_DEFAULT), "topic");
    auto* reply_topic =
        ensure(participant_->create_topic(kQueryReplies.name, kQueryReplies.type, fdds::TOPIC_QOS_DEFAULT), "topic");
    writer_ = ensure(ensure(participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT), "publisher")
                         ->create_datawriter_with_profile(request_topic, kQueryRequests.profile),
                     "request writer");
    reader_ = ensure(ensure(participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT), "subscriber")
                         ->create_datareader_with_profile(reply_topic, kQueryReplies.profile),
                     "reply reader");
  }
  fdds::DataWriter* writer() const { return writer_; }
  fdds::DataReader* reader() const { return reader_; }

 private:
  std::unique_ptr<fdds::DomainParticipant, ParticipantDeleter> participant_;
  fdds::DataWriter* writer_ = nullptr;
  fdds::DataReader* reader_ = nullptr;
};

// A responder process: started from a command line, SIGINT and reaped at the end.
class Process {
 public:
  explicit Process(const std::string& command) {
    std::istringstream words(command);
    for (std::string word; words >> word;) args_.push_back(word);
    if (args_.empty()) throw std::runtime_error("empty responder command");
    std::vector<char*> argv;
    for (std::string& arg : args_) argv.push_back(arg.data());
    argv.push_back(nullptr);
    if (posix_spawnp(&pid_, argv[0], nullptr, nullptr, argv.data(), environ) != 0)
      throw std::runtime_error("cannot start " + command);
  }
  ~Process() {
    ::kill(pid_, SIGINT);
    int status = 0;
    ::waitpid(pid_, &status, 0);
  }
  Process(const Process&) = delete;
  Process& operator=(const Process&) = delete;

 private:
  std::vector<std::string> args_;
  pid_t pid_ = 0;
};

struct Row {
  std::string name;
  std::string command;  // the responder process, "{domain}" replaced
  std::string query;
};

std::string replace_domain(std::string command, int domain) {
  for (std::size_t at; (at = command.find("{domain}")) != std::string::npos;)
    command.replace(at, 8, std::to_string(domain));
  return command;
}

double percentile(std::vector<double> sorted, double p) {
  std::sort(sorted.begin(), sorted.end());
  const auto index = static_cast<std::size_t>(p * static_cast<double>(sorted.size() - 1) + 0.5);
  return sorted[std::min(index, sorted.size() - 1)];
}

}  // namespace

int main(int argc, char** argv) {
  int n = 2000;
  int domain = 92;
  std::string store;
  std::string query = "*";
  const char* quick_env = std::getenv("WPCA_BENCH_QUICK");
  if (quick_env != nullptr && std::strcmp(quick_env, "0") != 0) n = 100;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--quick") {
      n = 100;
    } else if (arg == "--n" && i + 1 < argc) {
      n = std::atoi(argv[++i]);
    } else if (arg == "--domain" && i + 1 < argc) {
      domain = std::atoi(argv[++i]);
    } else if (arg == "--store" && i + 1 < argc) {
      store = argv[++i];
    } else if (arg == "--query" && i + 1 < argc) {
      query = argv[++i];
    } else {
      std::fprintf(stderr,
                   "usage: dds_roundtrip_bench [--n N] [--quick] [--domain D] [--store \"CMD {domain}\"] [--query Q]\n");
      return 2;
    }
  }
  if (n < 1) n = 1;

  const std::filesystem::path echo = std::filesystem::read_symlink("/proc/self/exe").parent_path() / "dds_echo";
  std::vector<Row> rows{{"raw Fast DDS, dds_echo (8 beliefs)", echo.string() + " --domain {domain} --beliefs 8", "*"}};
  if (!store.empty()) rows.push_back({"store: " + store, store, query});

  const char* qos_env = std::getenv(wpca::dds::kQosFileEnv);
  try {
    std::printf("dds_roundtrip_bench: %d round trips per row, domain %d, one request in flight\n\n", n, domain);
    std::printf("| case | query | round trips | p50 (us) | p99 (us) | mean (us) | max (us) |\n");
    std::printf("|---|---|---|---|---|---|---|\n");
    std::fflush(stdout);  // before the responder writes to the same terminal
    const std::string client = "bench-" + std::to_string(::getpid());
    for (const Row& row : rows) {
      // One requester per row: each responder is matched afresh.
      Requester requester(domain, qos_env != nullptr ? qos_env : WPCA_QOS_FILE);
      Process responder(replace_domain(row.command, domain));
      unsigned long long next_id = 1;
      const MakeRequest make_request = [&] {
        ShapeQueryRequest request;
        request.client(client);
        request.request_id(next_id++);
        request.query(row.query);
        return request;
      };
      await_responder(requester.writer(), requester.reader(), make_request, 20.0);
      measure_roundtrip(requester.writer(), requester.reader(), make_request, std::min(n, 50));  // warm-up
      const std::vector<double> us = measure_roundtrip(requester.writer(), requester.reader(), make_request, n);
      double sum = 0;
      for (double x : us) sum += x;
      std::printf("| %s | %s | %zu | %.0f | %.0f | %.0f | %.0f |\n", row.name.c_str(), row.query.c_str(), us.size(),
                  percentile(us, 0.50), percentile(us, 0.99), sum / static_cast<double>(us.size()),
                  *std::max_element(us.begin(), us.end()));
      std::fflush(stdout);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "dds_roundtrip_bench: %s\n", e.what());
    return 1;
  }
  return 0;
}
