// `wpca fleet` (issue 10 §1): the robots of a DDS domain, live.
//   wpca fleet                 a table refreshed every second (Ctrl-C to stop)
//   wpca fleet --json          wait for discovery, print the fleet once as JSON
//   wpca fleet serve           a Fast DDS Discovery Server for networks without multicast
#include "fleet.hpp"

#include <atomic>
#include <csignal>
#include <cstdlib>
#include <iostream>
#include <thread>

#include <unistd.h>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "wpca/nodes/fleet.hpp"

namespace wpca::app {

namespace {

std::atomic<bool> g_fleet_stop{false};
extern "C" void on_fleet_signal(int) { g_fleet_stop = true; }

struct FleetCommand {
  int domain = [] {
    const char* env = std::getenv("WPCA_DOMAIN");
    return env && *env ? std::atoi(env) : 0;
  }();
  bool json = false;
  double wait_s = 3.0;
  double gone_after_s = 3.0;
  double duration_s = 0.0;  // 0: until Ctrl-C
  std::string listen = "127.0.0.1:11811";
};

FleetCommand g_fleet;
CLI::App *g_fleet_cmd = nullptr, *g_serve_cmd = nullptr;

nlohmann::json peer_json(const nodes::PeerInfo& p) {
  return {{"robot", p.robot},
          {"alive", p.alive},
          {"silent_s", p.silent_s},
          {"pid", p.pid},
          {"host", p.host},
          {"heartbeat", p.heartbeat},
          {"comebacks", p.comebacks},
          {"program", p.state.program},
          {"goal", p.state.goal},
          {"plan", p.state.plan},
          {"state", p.state.state},
          {"last_cycle", p.state.last_cycle},
          {"belief_count", p.state.belief_count},
          {"world_frame_known", p.state.world_frame_known},
          {"done", p.state.done},
          {"message", p.state.message}};
}

std::string table(const std::vector<nodes::PeerInfo>& peers) {
  std::string out = fmt::format("{:<16} {:<6} {:>8} {:<22} {:<24} {:>7} {:>8} {:<6}\n", "ROBOT", "STATE", "SILENT", "PROGRAM", "PLAN / STATE", "CYCLE",
                                "BELIEFS", "FRAME");
  for (const auto& p : peers) {
    std::string program = p.state.program;
    if (const auto slash = program.rfind('/'); slash != std::string::npos) program = program.substr(slash + 1);
    out += fmt::format("{:<16} {:<6} {:>7.1f}s {:<22} {:<24} {:>7} {:>8} {:<6}\n", p.robot, p.alive ? "alive" : "gone", p.silent_s, program.substr(0, 22),
                       (p.state.plan + " / " + p.state.state).substr(0, 24), p.state.last_cycle, p.state.belief_count,
                       p.state.world_frame_known ? "world" : "-");
  }
  if (peers.empty()) out += "(no robot heard yet)\n";
  return out;
}

int run_list() {
  nodes::FleetOptions options;
  options.gone_after = std::chrono::milliseconds(static_cast<long>(g_fleet.gone_after_s * 1000));
  auto observer = nodes::FleetNode::start({g_fleet.domain, ""}, options, {}, [](const nodes::FleetEvent& e) {
    if (!g_fleet.json) std::cerr << fmt::format("wpca fleet: {} {}{}\n", e.robot, nodes::fleet_event_name(e.kind), e.detail.empty() ? "" : " (" + e.detail + ")");
  });
  if (!observer) {
    std::cerr << "wpca fleet: " << observer.error().message << "\n";
    return 1;
  }
  const auto start = std::chrono::steady_clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
  if (g_fleet.json) {
    while (!g_fleet_stop && elapsed() < g_fleet.wait_s) std::this_thread::sleep_for(std::chrono::milliseconds(50));
    nlohmann::json robots = nlohmann::json::array();
    for (const auto& p : (*observer)->peers()) robots.push_back(peer_json(p));
    std::cout << nlohmann::json{{"domain", g_fleet.domain}, {"robots", robots}}.dump(2) << "\n";
    return 0;
  }
  std::cerr << fmt::format("wpca fleet: watching DDS domain {} (robots silent for {:.1f} s are gone); Ctrl-C to stop\n", g_fleet.domain,
                           g_fleet.gone_after_s);
  const bool tty = isatty(1);
  while (!g_fleet_stop && (g_fleet.duration_s <= 0 || elapsed() < g_fleet.duration_s)) {
    std::this_thread::sleep_for(std::chrono::seconds(1));
    if (tty) std::cout << "\x1b[H\x1b[2J";  // refresh in place on a terminal; a log gets one table a second
    std::cout << fmt::format("fleet on DDS domain {} at {:.0f} s\n", g_fleet.domain, elapsed()) << table((*observer)->peers()) << std::flush;
  }
  return 0;
}

int run_serve() {
  auto server = nodes::DiscoveryServer::start(g_fleet.listen);
  if (!server) {
    std::cerr << "wpca fleet serve: " << server.error().message << "\n";
    return 1;
  }
  std::cerr << fmt::format("wpca fleet serve: Discovery Server listening on {} (UDP); robots join it with --discovery-server {}; Ctrl-C to stop\n",
                           (*server)->address(), (*server)->address());
  std::size_t last = 0;
  const auto start = std::chrono::steady_clock::now();
  while (!g_fleet_stop &&
         (g_fleet.duration_s <= 0 || std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() < g_fleet.duration_s)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    if (const std::size_t n = (*server)->clients(); n != last) {
      std::cerr << fmt::format("wpca fleet serve: {} participant(s) registered\n", n);
      last = n;
    }
  }
  return 0;
}

}  // namespace

void add_fleet_commands(CLI::App& app) {
  g_fleet_cmd = app.add_subcommand("fleet", "the robots on a DDS domain: alive or gone, what they run and know");
  g_fleet_cmd->add_option("--domain", g_fleet.domain, "DDS domain id, 0..232 (default: $WPCA_DOMAIN, else 0)")->check(CLI::Range(0, 232))->capture_default_str();
  g_fleet_cmd->add_flag("--json", g_fleet.json, "print the fleet once as JSON (after --wait seconds of discovery)");
  g_fleet_cmd->add_option("--wait", g_fleet.wait_s, "seconds of discovery before --json prints")->check(CLI::PositiveNumber)->capture_default_str();
  g_fleet_cmd->add_option("--gone-after", g_fleet.gone_after_s, "seconds of silence after which a robot is gone")->check(CLI::PositiveNumber)->capture_default_str();
  g_fleet_cmd->add_option("--duration", g_fleet.duration_s, "stop after this many seconds (default: at Ctrl-C)")->check(CLI::NonNegativeNumber);
  g_fleet_cmd->footer("Without multicast: `wpca fleet serve` here, and `--discovery-server HOST:PORT` on this and every other wpca command.");
  g_serve_cmd = g_fleet_cmd->add_subcommand("serve", "run a Fast DDS Discovery Server (for networks without multicast)");
  g_serve_cmd->add_option("--listen", g_fleet.listen, "HOST:PORT to listen on (UDP)")->capture_default_str();
  g_serve_cmd->add_option("--duration", g_fleet.duration_s, "stop after this many seconds (default: at Ctrl-C)")->check(CLI::NonNegativeNumber);
}

int run_fleet() {
  if (!g_fleet_cmd || !g_fleet_cmd->parsed()) return -1;
  std::signal(SIGINT, on_fleet_signal);
  std::signal(SIGTERM, on_fleet_signal);
  if (g_serve_cmd->parsed()) return run_serve();
  return run_list();
}

}  // namespace wpca::app
