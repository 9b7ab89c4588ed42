// dds_roundtrip_bench -- round trips of the shape-query protocol over Fast DDS,
// between two processes on this machine (shared memory, the default
// transports), one request in flight at a time: the real belief store beside
// raw Fast DDS carrying the same reply, in one run.
//
//   dds_roundtrip_bench [--n N] [--quick] [--domain D] [--query Q]
//                       [--wpca PATH] [--robot FILE] [--world FILE]
//                       [--store "CMD {domain} {store}"]
//
// What it does, all of it from this one command:
//  1. `wpca replay --world W --pose ... --store TMP/store.sqlite
//     --exit-when-done` fills a store file with real lab beliefs (4 poses).
//  2. The store row: `wpca service beliefs --robot R --store TMP/store.sqlite
//     --domain D+1` (or --store CMD, "{domain}" and "{store}" replaced).
//  3. Its first reply to Q (default a corner query with `where`) is written,
//     CDR-serialized, to TMP/reply.cdr.
//  4. The raw row: `dds_echo --reply TMP/reply.cdr --domain D` answers every
//     request with exactly those bytes (only client and request_id differ).
//     That is the fairest simple floor: the same beliefs, strings and
//     sequence lengths on the wire, so the rows differ only by what the store
//     does per request (parse, lookup, conversion, its threads and locks).
//  5. Both rows are measured in alternating blocks of round trips (each row
//     on its own domain, both responders alive), so that the load of a busy
//     machine falls on both alike; then p50, p99, mean, the ratios store/raw
//     and whether the goal (store <= 1.5x raw) is met are printed.
// Each block uses measure_roundtrip(), the hook a store-side bench reuses.
//
// wpca and dds_echo are found beside this binary (wpca: --wpca), the robot
// and the world in this source tree's examples/. N defaults to 2000 per row;
// --quick or WPCA_BENCH_QUICK=1 makes it 100 (the ctest smoke run). QoS:
// profile "wpca.requests" of config/wpca_qos.xml (or $WPCA_QOS).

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

#include <fcntl.h>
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
#include <fstream>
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

// Waits for the reply to `request_id` (copied to `out` if given); false after `timeout_s`.
bool take_reply(fdds::DataReader* reader, unsigned long long request_id, double timeout_s, ShapeQueryReply* out = nullptr) {
  const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(timeout_s));
  ShapeQueryReply reply;
  fdds::SampleInfo info;
  while (Clock::now() < deadline) {
    while (reader->take_next_sample(&reply, &info) == ReturnCode_t::RETCODE_OK)
      if (info.valid_data && reply.request_id() == request_id) {
        if (out != nullptr) *out = reply;
        return true;
      }
    reader->wait_for_unread_message(eprosima::fastrtps::Duration_t(0.05));
  }
  return false;
}

// Until a responder answers: both matches, then requests resent every 50 ms
// until one reply comes back (the responder's writer may match our reader a
// moment after ours matched it; replies written before that are lost).
// Returns that first reply; gives up early once `alive` says the responder ended.
ShapeQueryReply await_responder(fdds::DataWriter* writer, fdds::DataReader* reader, const MakeRequest& make_request,
                                double timeout_s, const std::function<bool()>& alive) {
  const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(timeout_s));
  for (;;) {
    fdds::PublicationMatchedStatus published;
    fdds::SubscriptionMatchedStatus subscribed;
    writer->get_publication_matched_status(published);
    reader->get_subscription_matched_status(subscribed);
    if (published.current_count > 0 && subscribed.current_count > 0) break;
    if (!alive()) throw std::runtime_error("the responder ended before it matched");
    if (Clock::now() > deadline) throw std::runtime_error("no responder matched");
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  for (;;) {
    ShapeQueryRequest request = make_request();
    writer->write(&request);
    ShapeQueryReply reply;
    if (take_reply(reader, request.request_id(), 0.05, &reply)) return reply;
    if (Clock::now() > deadline || !alive()) throw std::runtime_error("the responder matched but never answered");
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
    // Replies come in the answering robot's partition wpca/R (idl/README.md): read them all.
    fdds::SubscriberQos in_robot_partitions = fdds::SUBSCRIBER_QOS_DEFAULT;
    in_robot_partitions.partition().push_back("wpca/*");
    reader_ = ensure(ensure(participant_->create_subscriber(in_robot_partitions), "subscriber")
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

std::vector<std::string> split_words(const std::string& command) {
  std::istringstream words(command);
  std::vector<std::string> out;
  for (std::string word; words >> word;) out.push_back(word);
  return out;
}

std::string joined(const std::vector<std::string>& args) {
  std::string out;
  for (const std::string& arg : args) out += (out.empty() ? "" : " ") + arg;
  return out;
}

// A child process: started from its arguments with its stdout on /dev/null
// (the table is ours; stderr stays), SIGINT and reaped at the end unless it
// was waited for.
class Process {
 public:
  explicit Process(std::vector<std::string> args) : args_(std::move(args)) {
    if (args_.empty()) throw std::runtime_error("empty command");
    std::vector<char*> argv;
    for (std::string& arg : args_) argv.push_back(arg.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
    const int failed = posix_spawnp(&pid_, argv[0], &actions, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    if (failed != 0) throw std::runtime_error("cannot start " + joined(args_));
  }
  ~Process() {
    if (pid_ == 0) return;
    ::kill(pid_, SIGINT);
    int status = 0;
    ::waitpid(pid_, &status, 0);
  }
  Process(const Process&) = delete;
  Process& operator=(const Process&) = delete;

  // Waits up to `timeout_s` for the process to end; its exit code, or -1
  // when it was killed by a signal or did not end in time (then it is killed).
  int wait(double timeout_s) {
    const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(timeout_s));
    int status = 0;
    while (::waitpid(pid_, &status, WNOHANG) == 0) {
      if (Clock::now() > deadline) {
        ::kill(pid_, SIGKILL);
        ::waitpid(pid_, &status, 0);
        pid_ = 0;
        return -1;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    pid_ = 0;
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
  std::string command() const { return joined(args_); }
  // False once the process has ended (it is reaped then).
  bool running() {
    int status = 0;
    if (pid_ == 0 || ::waitpid(pid_, &status, WNOHANG) == 0) return pid_ != 0;
    pid_ = 0;
    return false;
  }

 private:
  std::vector<std::string> args_;
  pid_t pid_ = 0;
};

// A temporary directory, removed with everything in it at the end.
class TempDir {
 public:
  TempDir() {
    std::string pattern = (std::filesystem::temp_directory_path() / "dds_roundtrip_bench-XXXXXX").string();
    if (::mkdtemp(pattern.data()) == nullptr) throw std::runtime_error("cannot create a temporary directory");
    path_ = pattern;
  }
  ~TempDir() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

std::string replace_all(std::string text, const std::string& what, const std::string& with) {
  for (std::size_t at = 0; (at = text.find(what, at)) != std::string::npos; at += with.size()) text.replace(at, what.size(), with);
  return text;
}

// `reply` as CDR bytes in `path` (dds_echo --reply reads them back); returns the byte count.
std::size_t write_reply(const ShapeQueryReply& reply, const std::filesystem::path& path) {
  wpca::msg::ShapeQueryReplyPubSubType type;
  ShapeQueryReply copy = reply;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(&copy)());
  if (!type.serialize(&copy, &payload)) throw std::runtime_error("cannot serialize the store's reply");
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(payload.data), static_cast<std::streamsize>(payload.length));
  if (!out.flush()) throw std::runtime_error("cannot write " + path.string());
  return payload.length;
}

double percentile(std::vector<double> sorted, double p) {
  std::sort(sorted.begin(), sorted.end());
  const auto index = static_cast<std::size_t>(p * static_cast<double>(sorted.size() - 1) + 0.5);
  return sorted[std::min(index, sorted.size() - 1)];
}

// One row: a responder on its own domain, our requester there, its samples.
struct Row {
  std::string name;
  int domain = 0;
  std::unique_ptr<Requester> requester;
  std::unique_ptr<Process> responder;
  MakeRequest make_request;
  std::vector<double> us;
};

struct Stats {
  double p50 = 0, p99 = 0, mean = 0, max = 0;
};

Stats stats(const std::vector<double>& us) {
  Stats s;
  for (double x : us) s.mean += x;
  s.mean /= static_cast<double>(us.size());
  s.p50 = percentile(us, 0.50);
  s.p99 = percentile(us, 0.99);
  s.max = *std::max_element(us.begin(), us.end());
  return s;
}

// Starts `command` as the responder of `row` and waits for its first reply.
ShapeQueryReply start(Row& row, std::vector<std::string> command, const std::string& qos_file, const std::string& client,
                      const std::string& query) {
  row.requester = std::make_unique<Requester>(row.domain, qos_file);
  row.responder = std::make_unique<Process>(std::move(command));
  auto next_id = std::make_shared<unsigned long long>(1);
  row.make_request = [client, query, next_id] {
    ShapeQueryRequest request;
    request.client(client);
    request.request_id((*next_id)++);
    request.query(query);
    return request;
  };
  try {
    return await_responder(row.requester->writer(), row.requester->reader(), row.make_request, 30.0,
                           [&row] { return row.responder->running(); });
  } catch (const std::exception& e) {
    throw std::runtime_error(row.responder->command() + ": " + e.what());
  }
}

constexpr double kGoal = 1.5;  // the store's round trip at most 1.5x raw Fast DDS

}  // namespace

int main(int argc, char** argv) {
  const std::filesystem::path here = std::filesystem::read_symlink("/proc/self/exe").parent_path();
  int n = 2000;
  int domain = 96;  // raw row; the store row is domain + 1
  std::string query = "e wr [R x R] wr Z3 where kind == concave";
  std::string wpca = (here / "wpca").string();
  std::string robot = WPCA_SOURCE_DIR "/examples/robots/symmbot.wp";
  std::string world = WPCA_SOURCE_DIR "/examples/worlds/lab.wp";
  std::string store_command = "{wpca} service beliefs --robot {robot} --store {store} --domain {domain}";
  const char* quick_env = std::getenv("WPCA_BENCH_QUICK");
  if (quick_env != nullptr && std::strcmp(quick_env, "0") != 0) n = 100;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    const bool has_value = i + 1 < argc;
    if (arg == "--quick") {
      n = 100;
    } else if (arg == "--n" && has_value) {
      n = std::atoi(argv[++i]);
    } else if (arg == "--domain" && has_value) {
      domain = std::atoi(argv[++i]);
    } else if (arg == "--query" && has_value) {
      query = argv[++i];
    } else if (arg == "--wpca" && has_value) {
      wpca = argv[++i];
    } else if (arg == "--robot" && has_value) {
      robot = argv[++i];
    } else if (arg == "--world" && has_value) {
      world = argv[++i];
    } else if (arg == "--store" && has_value) {
      store_command = argv[++i];
    } else {
      std::fprintf(stderr,
                   "usage: dds_roundtrip_bench [--n N] [--quick] [--domain D] [--query Q] [--wpca PATH] [--robot FILE]\n"
                   "                           [--world FILE] [--store \"CMD {domain} {store}\"]\n");
      return 2;
    }
  }
  if (n < 1) n = 1;
  const int store_domain = domain + 1;

  const char* qos_env = std::getenv(wpca::dds::kQosFileEnv);
  const std::string qos_file = qos_env != nullptr ? qos_env : WPCA_QOS_FILE;
  const std::string client = "bench-" + std::to_string(::getpid());
  try {
    const TempDir temp;
    const std::string store_file = (temp.path() / "store.sqlite").string();
    // 1. Real lab beliefs in a store file.
    {
      Process replay({wpca, "replay", "--world", world, "--robot", robot, "--pose", "1,1,-45", "--pose", "1,1,-20", "--pose",
                      "1,1,-70", "--pose", "4,3,135", "--store", store_file, "--exit-when-done", "--domain",
                      std::to_string(store_domain)});
      if (const int code = replay.wait(120.0); code != 0)
        throw std::runtime_error(replay.command() + " failed (exit " + std::to_string(code) + ")");
    }
    // 2, 3. The store, and its reply to the query.
    std::vector<Row> rows(2);
    Row& raw = rows[0];
    Row& store = rows[1];
    raw.domain = domain;
    store.domain = store_domain;
    std::string command = replace_all(store_command, "{domain}", std::to_string(store_domain));
    command = replace_all(replace_all(replace_all(command, "{store}", store_file), "{wpca}", wpca), "{robot}", robot);
    const ShapeQueryReply reply = start(store, split_words(command), qos_file, client, query);
    if (reply.error() != wpca::msg::QUERY_OK)
      throw std::runtime_error("the store answered '" + query + "' with error " + std::to_string(static_cast<int>(reply.error())) +
                               ": " + reply.error_message().to_string());
    if (reply.matches().empty()) throw std::runtime_error("the store has no match for '" + query + "': nothing to carry");
    const std::filesystem::path reply_file = temp.path() / "reply.cdr";
    const std::size_t bytes = write_reply(reply, reply_file);
    // 4. The raw floor with the same reply.
    start(raw, {(here / "dds_echo").string(), "--domain", std::to_string(domain), "--reply", reply_file.string()}, qos_file, client,
          query);
    const std::string beliefs = std::to_string(reply.matches().size()) + " beliefs";
    raw.name = "raw Fast DDS, dds_echo (the store's reply, " + beliefs + ")";
    store.name = "store: wpca service beliefs (" + beliefs + ")";

    std::printf("dds_roundtrip_bench: %d round trips per row, one request in flight, alternating blocks\n", n);
    std::printf("query '%s': %zu beliefs (%u matches), %zu bytes of CDR per reply; raw on domain %d, store on %d\n\n",
                query.c_str(), reply.matches().size(), reply.total_matches(), bytes, domain, store_domain);
    // 5. Warm-up, then alternating blocks.
    for (Row& row : rows) measure_roundtrip(row.requester->writer(), row.requester->reader(), row.make_request, std::min(n, 50));
    const int block = std::max(1, std::min(100, n / 4));
    for (int done = 0; done < n; done += block) {
      for (Row& row : rows) {
        const std::vector<double> us =
            measure_roundtrip(row.requester->writer(), row.requester->reader(), row.make_request, std::min(block, n - done));
        row.us.insert(row.us.end(), us.begin(), us.end());
      }
    }
    std::printf("| case | round trips | p50 (us) | p99 (us) | mean (us) | max (us) |\n");
    std::printf("|---|---|---|---|---|---|\n");
    for (const Row& row : rows) {
      const Stats s = stats(row.us);
      std::printf("| %s | %zu | %.0f | %.0f | %.0f | %.0f |\n", row.name.c_str(), row.us.size(), s.p50, s.p99, s.mean, s.max);
    }
    const Stats r = stats(raw.us), s = stats(store.us);
    const double p50 = s.p50 / r.p50, p99 = s.p99 / r.p99, mean = s.mean / r.mean;
    std::printf("\nstore / raw: p50 %.2fx, p99 %.2fx, mean %.2fx; goal <= %.1fx: p50 %s, p99 %s\n", p50, p99, mean, kGoal,
                p50 <= kGoal ? "met" : "NOT met", p99 <= kGoal ? "met" : "NOT met");
    std::fflush(stdout);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "dds_roundtrip_bench: %s\n", e.what());
    return 1;
  }
  return 0;
}
