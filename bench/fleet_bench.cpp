// Fleet sharing benchmarks (issue 10 §5), side by side in one run:
//   transfer   belief sets of 1k, 10k, 100k beliefs between two processes
//              through FleetNode::fetch (request, chunks, credit, validation),
//              then the time to adopt the set (BeliefStore::adopt, Algorithm 4),
//              beside a raw Fast DDS transfer of the same chunks (a plain
//              reliable keep-all writer and reader, no window, no checks);
//              prints beliefs/s, time to adopt and the ratio.
//   discovery  time until N robots (2..8 processes) all see each other,
//              with multicast discovery and with the Discovery Server.
// The processes are this binary started again in a child role.
//   fleet_bench [--quick] [--domain D]
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <string>
#include <thread>
#include <vector>

#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "wpca/dds/participant.hpp"
#include "wpca/msg/wpcaPubSubTypes.h"
#include "wpca/beliefs/store.hpp"
#include "wpca/nodes/fleet_node.hpp"
#include "wpca/wplang/compiler.hpp"

#include "bench_support.hpp"

namespace {

using wpca::bench::planes;
using wpca::bench::spawn_self;
using wpca::bench::wait_child;

using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

constexpr wpca::dds::TopicSpec kRawChunks{"bench/raw_chunks", "wpca::msg::BeliefSetChunk", "wpca.transfer"};
constexpr wpca::dds::TopicSpec kRawAck{"bench/raw_done", "wpca::msg::BeliefSetAck", "wpca.requests"};
constexpr std::size_t kPerChunk = 1000;
constexpr std::size_t kMaxAdopt = 30000;

double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }




// --- child roles -------------------------------------------------------------------

// Serves n beliefs as robot "server" until killed.
int child_serve(int domain, std::size_t n) {
  const auto set = planes(n);
  auto node = wpca::nodes::FleetNode::start({domain, "server"}, {}, [&](const std::string&) -> wpca::Expected<std::vector<wpca::beliefs::Belief>> { return set; });
  if (!node) return 1;
  for (;;) std::this_thread::sleep_for(1s);
}

// Writes n beliefs in raw chunks once the reader matched, waits for its "done", repeats per request.
int child_raw(int domain, std::size_t n) {
  auto p = wpca::dds::Participant::create(domain, "raw-writer", {"server"});
  if (!p) return 1;
  auto w = (*p)->writer<wpca::msg::BeliefSetChunkPubSubType>(kRawChunks);
  auto done = (*p)->fleet_reader<wpca::msg::BeliefSetAckPubSubType>(kRawAck);
  if (!w || !done) return 1;
  const auto set = planes(n);
  std::vector<wpca::msg::BeliefSetChunk> chunks;
  for (std::size_t first = 0; first < n; first += kPerChunk) {
    wpca::msg::BeliefSetChunk c;
    c.robot("server");
    c.index(static_cast<std::uint32_t>(first / kPerChunk));
    c.count(static_cast<std::uint32_t>((n + kPerChunk - 1) / kPerChunk));
    for (std::size_t i = first; i < std::min(n, first + kPerChunk); ++i) {
      const auto& b = set[i];
      wpca::msg::Belief m;
      m.robot("server");
      m.id(b.id);
      m.type(wpca::msg::BELIEF_PLANE);
      m.name(b.name);
      m.value(b.flat_value());
      m.uncertainty(b.flat_sigma());
      m.wp(b.wp);
      m.source_robot(b.source_robot);
      m.revision(1);
      m.observations(1);
      c.beliefs().push_back(m);
    }
    chunks.push_back(std::move(c));
  }
  for (;;) {
    // The reader asks with an ack whose request_id starts a round.
    wpca::msg::BeliefSetAck a;
    eprosima::fastdds::dds::SampleInfo info;
    if (!(*done)->wait_for_unread_message(eprosima::fastrtps::Duration_t(1, 0))) continue;
    while ((*done)->take_next_sample(&a, &info) == ReturnCode_t::RETCODE_OK)
      if (info.valid_data)
        for (auto& c : chunks) {
          c.request_id(a.request_id());
          (*w)->write(&c);
        }
  }
}

// One robot that exits 0 as soon as it sees `n - 1` peers (or 1 after 60 s).
int child_robot(int domain, int index, int n) {
  wpca::nodes::FleetOptions o;
  o.heartbeat = 50ms;
  auto node = wpca::nodes::FleetNode::start({domain, fmt::format("robot{}", index)}, o);
  if (!node) return 1;
  const auto start = Clock::now();
  while (since(start) < 60) {
    if (static_cast<int>((*node)->peers().size()) >= n - 1) {
      std::this_thread::sleep_for(500ms);  // keep beating so the others see this one too
      return 0;
    }
    std::this_thread::sleep_for(5ms);
  }
  return 1;
}

// --- measurements ---------------------------------------------------------------------

struct TransferRow {
  std::size_t beliefs;
  double fleet_s, raw_s, adopt_s = 0;
  std::size_t added = 0;
};

// A Symmbot store (examples/robots/symmbot.wp) that knows its world frame:
// what a robot that joined the peer's world frame adopts into.
wpca::Expected<wpca::beliefs::BeliefStore> localized_store() {
  auto program = wpca::lang::load_program(std::string(WPCA_SOURCE_DIR) + "/examples/robots/symmbot.wp");
  if (!program) return program.error();
  auto store = wpca::beliefs::BeliefStore::from_program("client", *program);
  if (!store) return store.error();
  auto state = store->state();
  state.world_frame_known = true;
  if (auto ok = store->restore(store->snapshot(), state); !ok) return ok.error();
  return store;
}

double raw_transfer(wpca::dds::Participant& p, eprosima::fastdds::dds::DataWriter* ask, eprosima::fastdds::dds::DataReader* chunks, std::size_t n,
                    std::uint64_t round) {
  wpca::msg::BeliefSetAck a;
  a.requester("client");
  a.request_id(round);
  const auto start = Clock::now();
  ask->write(&a);
  std::size_t got = 0;
  wpca::msg::BeliefSetChunk c;
  eprosima::fastdds::dds::SampleInfo info;
  while (got < n && since(start) < 120) {
    if (!chunks->wait_for_unread_message(eprosima::fastrtps::Duration_t(0, 100'000'000))) continue;
    while (chunks->take_next_sample(&c, &info) == ReturnCode_t::RETCODE_OK)
      if (info.valid_data && c.request_id() == round) got += c.beliefs().size();
  }
  (void)p;
  return got >= n ? since(start) : -1;
}

int bench_transfer(int domain, bool quick, std::vector<std::size_t> sizes) {
  if (sizes.empty()) sizes = quick ? std::vector<std::size_t>{1000} : std::vector<std::size_t>{1000, 10000, 100000};
  const int rounds = quick ? 1 : 3;
  std::vector<TransferRow> rows;
  for (const std::size_t n : sizes) {
    TransferRow row{n, 1e9, 1e9};
    {  // ours
      const pid_t server = spawn_self({"fleet_bench", "child-serve", std::to_string(domain), std::to_string(n)});
      auto client = wpca::nodes::FleetNode::start({domain, "client"});
      if (!client) return 1;
      for (int r = 0; r < rounds; ++r) {
        wpca::nodes::FetchOptions f;
        f.beliefs_per_chunk = kPerChunk;
        f.with_images = false;
        const auto start = Clock::now();
        auto got = (*client)->fetch("server", f);
        const double s = since(start);
        if (!got || got->beliefs.size() != n) {
          std::cerr << "fleet_bench: fleet transfer failed: " << (got ? "short" : got.error().message) << "\n";
          kill(server, SIGKILL);
          return 1;
        }
        if (r > 0 || rounds == 1) row.fleet_s = std::min(row.fleet_s, s);  // the first round includes discovery when there are several
        // Time to adopt: Algorithm 4 into a localized store. Not above 30k:
        // the store's neighbour search grows faster than linearly (bench/README.md).
        if (r == rounds - 1 && n <= kMaxAdopt) {
          auto store = localized_store();
          if (!store) {
            std::cerr << "fleet_bench: " << store.error().message << "\n";
            return 1;
          }
          wpca::beliefs::Adoption how;
          how.source_robot = "server";
          const auto t0 = Clock::now();
          auto report = store->adopt(got->beliefs, how);
          row.adopt_s = since(t0);
          if (!report) {
            std::cerr << "fleet_bench: adopt: " << report.error().message << "\n";
            return 1;
          }
          row.added = report->added;
        }
      }
      kill(server, SIGKILL);
      wait_child(server);
    }
    {  // raw Fast DDS
      const pid_t writer = spawn_self({"fleet_bench", "child-raw", std::to_string(domain + 1), std::to_string(n)});
      auto p = wpca::dds::Participant::create(domain + 1, "raw-reader", {"client"});
      if (!p) return 1;
      auto ask = (*p)->writer<wpca::msg::BeliefSetAckPubSubType>(kRawAck);
      auto chunks = (*p)->fleet_reader<wpca::msg::BeliefSetChunkPubSubType>(kRawChunks);
      if (!ask || !chunks || !wpca::dds::wait_matched(*ask, 1, 20s) || !wpca::dds::wait_matched(*chunks, 1, 20s)) return 1;
      for (int r = 0; r < rounds + (rounds > 1 ? 1 : 0); ++r) {
        const double s = raw_transfer(**p, *ask, *chunks, n, static_cast<std::uint64_t>(r + 1));
        if (s < 0) {
          std::cerr << "fleet_bench: raw transfer timed out\n";
          kill(writer, SIGKILL);
          return 1;
        }
        if (r > 0 || rounds == 1) row.raw_s = std::min(row.raw_s, s);
      }
      kill(writer, SIGKILL);
      wait_child(writer);
    }
    rows.push_back(row);
    std::cout << fmt::format("transfer {:>7} beliefs: fleet {:7.3f} s ({:>8.0f} beliefs/s)   raw Fast DDS {:7.3f} s ({:>8.0f} beliefs/s)   ratio {:5.2f}"
                             "   {}\n",
                             n, row.fleet_s, static_cast<double>(n) / row.fleet_s, row.raw_s, static_cast<double>(n) / row.raw_s,
                             row.fleet_s / row.raw_s,
                             n <= kMaxAdopt ? fmt::format("adopt {:7.3f} s ({} added)", row.adopt_s, row.added) : std::string("adopt not timed"))
              << std::flush;
  }
  return 0;
}

int bench_discovery(int domain, bool quick) {
  const std::vector<int> counts = quick ? std::vector<int>{2} : std::vector<int>{2, 4, 8};
  auto server = wpca::nodes::DiscoveryServer::start("127.0.0.1:11877");
  if (!server) {
    std::cerr << "fleet_bench: " << server.error().message << "\n";
    return 1;
  }
  for (const int n : counts) {
    double seconds[2] = {0, 0};
    for (int mode = 0; mode < 2; ++mode) {
      const auto start = Clock::now();
      std::vector<pid_t> children;
      for (int i = 0; i < n; ++i) {
        std::vector<std::string> args{"fleet_bench", "child-robot", std::to_string(domain + 2 + mode), std::to_string(i), std::to_string(n)};
        if (mode == 1) args.push_back("127.0.0.1:11877");
        children.push_back(spawn_self(args));
      }
      int failures = 0;
      for (const pid_t c : children) failures += wait_child(c) != 0;
      seconds[mode] = since(start) - 0.5;  // each child lingers 0.5 s after it saw everyone
      if (failures) std::cerr << fmt::format("fleet_bench: {} of {} robots did not see all the others\n", failures, n);
    }
    std::cout << fmt::format("discovery {} robots: multicast {:6.2f} s   Discovery Server {:6.2f} s   ratio {:.2f}\n", n, seconds[0], seconds[1],
                             seconds[1] / seconds[0])
              << std::flush;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  spdlog::set_level(spdlog::level::warn);  // the nodes log every transfer and every peer at info
  const std::vector<std::string> args(argv, argv + argc);
  if (args.size() >= 4 && args[1] == "child-serve") return child_serve(std::stoi(args[2]), std::stoul(args[3]));
  if (args.size() >= 4 && args[1] == "child-raw") return child_raw(std::stoi(args[2]), std::stoul(args[3]));
  if (args.size() >= 5 && args[1] == "child-robot") {
    if (args.size() >= 6 && !wpca::nodes::use_discovery_server(args[5])) return 1;
    return child_robot(std::stoi(args[2]), std::stoi(args[3]), std::stoi(args[4]));
  }
  bool quick = false, transfer_only = false;
  int domain = 70;
  std::vector<std::size_t> sizes;
  for (std::size_t i = 1; i < args.size(); ++i) {
    if (args[i] == "--quick") quick = true;
    else if (args[i] == "--domain" && i + 1 < args.size()) domain = std::stoi(args[++i]);
    else if (args[i] == "--beliefs" && i + 1 < args.size()) {
      sizes.push_back(std::stoul(args[++i]));
      transfer_only = true;
    }
    else {
      std::cerr << "usage: fleet_bench [--quick] [--domain D] [--beliefs N ...]   (uses domains D..D+3; --beliefs: that transfer only)\n";
      return 2;
    }
  }
  std::cout << fmt::format("fleet_bench{}: two processes on this machine, DDS domains {}..{}\n", quick ? " --quick" : "", domain, domain + 3);
  if (int rc = bench_transfer(domain, quick, sizes); rc) return rc;
  return transfer_only ? 0 : bench_discovery(domain, quick);
}
