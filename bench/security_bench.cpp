// DDS Security overhead (issue 11 §4), side by side in one run: the same
// two-process exchanges without and with DDS Security (PKI-DH,
// Access-Permissions, AES-GCM-GMAC; a fleet made by wpca::security in a
// temporary folder):
//   transfer   a belief set of N beliefs through FleetNode::fetch;
//   query      a shape query round trip (QueryClient to a BeliefsNode).
// Prints each figure for both, and the ratio secure / plain.
// The server is this binary started again in a child role.
//   security_bench [--quick] [--domain D]   (domains D, D+1)
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "wpca/beliefs/persistence.hpp"
#include "wpca/beliefs/store.hpp"
#include "wpca/dds/participant.hpp"
#include "wpca/nodes/fleet_node.hpp"
#include "wpca/nodes/nodes.hpp"
#include "wpca/security/fleet_pki.hpp"
#include "wpca/wplang/compiler.hpp"

#include "bench_support.hpp"

namespace {

using wpca::bench::planes;
using wpca::bench::spawn_self;
using wpca::bench::wait_child;

using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;
namespace fs = std::filesystem;

double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }


wpca::Expected<std::unique_ptr<wpca::beliefs::BeliefStore>> symmbot_store(const std::string& robot) {
  auto program = wpca::lang::load_program(std::string(WPCA_SOURCE_DIR) + "/examples/robots/symmbot.wp");
  if (!program) return program.error();
  auto store = wpca::beliefs::BeliefStore::from_program(robot, *program);
  if (!store) return store.error();
  return std::make_unique<wpca::beliefs::BeliefStore>(std::move(*store));
}


bool secure_from(const std::string& fleet_dir) {
  if (fleet_dir == "-") return true;
  auto on = wpca::nodes::use_security(fleet_dir);
  if (!on) std::cerr << "security_bench: " << on.error().message << "\n";
  return static_cast<bool>(on);
}

// The robot "server": serves n beliefs to the fleet and answers shape queries, until killed.
int child_serve(int domain, std::size_t n, const std::string& fleet_dir) {
  if (!secure_from(fleet_dir)) return 1;
  const auto set = planes(n);
  auto store = symmbot_store("server");
  if (!store) return 1;
  auto beliefs = wpca::nodes::BeliefsNode::start({domain, "server"}, std::move(*store), nullptr);
  auto fleet = wpca::nodes::FleetNode::start({domain, "server"}, {}, [&](const std::string&) -> wpca::Expected<std::vector<wpca::beliefs::Belief>> { return set; });
  if (!beliefs || !fleet) return 1;
  for (;;) std::this_thread::sleep_for(1s);
}

struct Figures {
  double transfer_s = 0, query_s = 0;
};

// One mode: the server in a child, the client here; the best transfer of `rounds` and the median query of `queries`.
wpca::Expected<Figures> measure(int domain, std::size_t n, const std::string& fleet_dir, int rounds, int queries) {
  wpca::dds::set_security(std::nullopt);
  if (fleet_dir != "-" && !secure_from(fleet_dir)) return wpca::Error{wpca::ErrorCode::Invalid, "the fleet folder"};
  const pid_t server = spawn_self({"security_bench", "child-serve", std::to_string(domain), std::to_string(n), fleet_dir});
  Figures f;
  auto done = [&](wpca::Expected<Figures> r) {
    kill(server, SIGKILL);
    wait_child(server);
    wpca::dds::set_security(std::nullopt);
    return r;
  };
  {
    auto client = wpca::nodes::FleetNode::start({domain, "client"});
    if (!client) return done(client.error());
    f.transfer_s = 1e9;
    for (int r = 0; r < rounds + 1; ++r) {  // the first includes discovery and the handshake: not counted
      wpca::nodes::FetchOptions o;
      o.with_images = false;
      const auto start = Clock::now();
      auto got = (*client)->fetch("server", o);
      const double s = since(start);
      if (!got) return done(got.error());
      if (got->beliefs.size() != n) return done(wpca::Error{wpca::ErrorCode::Internal, "a short set"});
      if (r > 0) f.transfer_s = std::min(f.transfer_s, s);
    }
  }
  auto q = wpca::nodes::QueryClient::create(domain);
  if (!q) return done(q.error());
  std::vector<double> times;
  for (int i = 0; i < queries + 1; ++i) {
    const auto start = Clock::now();
    auto reply = (*q)->query("e ≀ Z2 ≀ R ≀ Z4", "server", 20s);
    const double s = since(start);
    if (!reply) return done(reply.error());
    if (i > 0) times.push_back(s);  // the first waits for matching
  }
  std::nth_element(times.begin(), times.begin() + static_cast<long>(times.size() / 2), times.end());
  f.query_s = times[times.size() / 2];
  q->reset();
  return done(f);
}

}  // namespace

int main(int argc, char** argv) {
  spdlog::set_level(spdlog::level::warn);
  const std::vector<std::string> args(argv, argv + argc);
  if (args.size() >= 5 && args[1] == "child-serve") return child_serve(std::stoi(args[2]), std::stoul(args[3]), args[4]);
  bool quick = false;
  int domain = 79;
  for (std::size_t i = 1; i < args.size(); ++i) {
    if (args[i] == "--quick") quick = true;
    else if (args[i] == "--domain" && i + 1 < args.size()) domain = std::stoi(args[++i]);
    else {
      std::cerr << "usage: security_bench [--quick] [--domain D]   (uses domains D, D+1)\n";
      return 2;
    }
  }
  const fs::path dir = fs::temp_directory_path() / fmt::format("wpca_security_bench_{}", getpid());
  fs::remove_all(dir);
  if (auto f = wpca::security::init_fleet(dir, {"bench"}); !f) return std::cerr << f.error().message << "\n", 1;
  for (const char* m : {"server", "client"})
    if (auto a = wpca::security::add_member(dir, m, {}); !a) return std::cerr << a.error().message << "\n", 1;
  wpca::security::IssueOptions client;
  client.kind = wpca::security::MemberKind::Client;
  if (auto a = wpca::security::add_member(dir, wpca::dds::kClientMember, client); !a)
    return std::cerr << a.error().message << "\n", 1;
  const std::vector<std::size_t> sizes = quick ? std::vector<std::size_t>{1000} : std::vector<std::size_t>{1000, 10000, 50000};
  const int rounds = quick ? 1 : 3, queries = quick ? 10 : 200;
  std::cout << fmt::format("security_bench{}: two processes on this machine (shared memory on), DDS domains {}, {}; "
                           "transfer: best of {}, query: median of {}\n",
                           quick ? " --quick" : "", domain, domain + 1, rounds, queries);
  int status = 0;
  for (const std::size_t n : sizes) {
    auto plain = measure(domain, n, "-", rounds, queries);
    auto secure = measure(domain + 1, n, dir.string(), rounds, queries);
    if (!plain || !secure) {
      std::cerr << "security_bench: " << (plain ? secure.error().message : plain.error().message) << "\n";
      status = 1;
      break;
    }
    std::cout << fmt::format("transfer {:>6} beliefs: plain {:7.3f} s   secure {:7.3f} s   ratio {:5.2f}\n", n, plain->transfer_s, secure->transfer_s,
                             secure->transfer_s / plain->transfer_s);
    std::cout << fmt::format("query round trip ({:>6}-belief server): plain {:7.0f} us   secure {:7.0f} us   ratio {:5.2f}\n", n, plain->query_s * 1e6,
                             secure->query_s * 1e6, secure->query_s / plain->query_s)
              << std::flush;
  }
  fs::remove_all(dir);
  return status;
}
