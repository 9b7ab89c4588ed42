// `wpca service beliefs`: the belief store as its own process: revise WP
// sets, persist, answer shape queries; --share: a member of the fleet.
#include <chrono>
#include <iostream>
#include <thread>

#include <fmt/format.h>

#include "brain_common.hpp"
#include "registry.hpp"
#include "wpca/robot/robot.hpp"
#include "signals.hpp"
#include "wpca/nodes/beliefs_node.hpp"
#include "wpca/nodes/fleet_node.hpp"

namespace wpca::app {

namespace {

struct BeliefsServiceOptions {
  StoreOptions store;
  // A plan adopts the world frame (state 14), not the first frame that shows one.
  bool executor_store = false;
  // Serve the store to the fleet and keep it in step with every peer (issue 11 §3).
  bool share = false;
  double sync_period_s = 10.0;
  int domain = default_domain();
  std::string robot_id;
};

class ServiceBeliefsCommand final : public Command {
 public:
  std::string name() const override { return "beliefs"; }
  std::string summary() const override { return "the belief store: revise WP sets, persist, answer shape queries"; }
  void configure(CLI::App& cmd) override {
    add_store(cmd, o_.store);
    cmd.add_flag("--executor", o_.executor_store,
                 "a plan executor drives this store: its plan adopts the world frame (Find World Frame state 14) instead of the "
                 "first frame that shows one");
    cmd.add_flag("--share", o_.share,
                 "join the fleet: serve this store to peers and keep it in step with every peer that knows its world frame "
                 "(one world frame for the fleet); outages and restarts are resynchronised");
    cmd.add_option("--sync-period", o_.sync_period_s, "with --share: seconds between resynchronisations with each peer")
        ->check(CLI::PositiveNumber)->capture_default_str();
    add_domain(cmd, o_.domain);
    add_robot_id(cmd, o_.robot_id);
  }
  bool handles_stop_signals() const override { return true; }
  int run(const AppOptions&) override;

 private:
  BeliefsServiceOptions o_;
};

int ServiceBeliefsCommand::run(const AppOptions&) {
  auto loaded = load_robot(o_.store.robot_file, o_.robot_id, o_.executor_store);
  if (!loaded) return std::cerr << "wpca service beliefs: " << loaded.error().to_string() << "\n", 1;
  auto db = open_db(o_.store.store, loaded->robot_id);
  if (!db) return std::cerr << "wpca service beliefs: " << db.error().message << "\n", 1;
  const nodes::NodeOptions node{o_.domain, loaded->robot_id};
  robot::RobotConfig config;
  config.node = node;
  config.open_store = [&]() -> Expected<robot::StoreParts> { return robot::StoreParts{std::move(loaded->store), std::move(*db)}; };
  config.on_revision = [](const nodes::BeliefsProgress& p) { print_frame(p, 0); };
  auto services = robot::make_robot(std::move(config));
  if (!services) return std::cerr << "wpca service beliefs: " << services.error().message << "\n", 1;
  nodes::BeliefsNode* const beliefs_node = (*services)->beliefs();
  std::cerr << fmt::format("wpca service beliefs: store of '{}' ({}) at frame {}\n", node.robot_id, o_.store.store, beliefs_node->last_seq());
  std::cerr << fmt::format("wpca service beliefs: revising WP sets and answering shape queries on DDS domain {}; Ctrl-C to stop\n", node.domain_id);
  // --share: the fleet (its heartbeat says what the store knows) and the synchronisation with each peer.
  std::unique_ptr<nodes::FleetNode> fleet;
  std::unique_ptr<nodes::FleetSync> sync;
  if (o_.share) {
    auto* store = beliefs_node;
    auto f = nodes::FleetNode::start(
        node, {}, [store](const std::string& query) { return store->belief_set(query); },
        [](const nodes::FleetEvent& e) {
          std::cout << fmt::format("fleet: {} {}{}\n", e.robot, nodes::fleet_event_name(e.kind), e.detail.empty() ? "" : " (" + e.detail + ")")
                    << std::flush;
        });
    if (!f) return std::cerr << "wpca service beliefs: --share: " << f.error().message << "\n", 1;
    fleet = std::move(*f);
    nodes::SyncOptions so;
    so.period = std::chrono::milliseconds(static_cast<long long>(o_.sync_period_s * 1000));
    auto s = nodes::FleetSync::start(*fleet, *store, so, [](const nodes::SyncEvent& e) {
      std::string line = fmt::format("sync: {} {}", e.peer, nodes::sync_event_name(e.kind));
      if (e.kind == nodes::SyncEvent::Kind::Synced)
        line += fmt::format(": {} received, {} added, {} merged, {} skipped ({})", e.received, e.added, e.merged, e.skipped, e.detail);
      else if (!e.detail.empty())
        line += ": " + e.detail;
      std::cout << line << "\n" << std::flush;
    });
    if (!s) return std::cerr << "wpca service beliefs: --share: " << s.error().message << "\n", 1;
    sync = std::move(*s);
    std::cerr << fmt::format("wpca service beliefs: sharing with the fleet as '{}' (resynchronising every {:.0f} s)\n", node.robot_id,
                             o_.sync_period_s);
  }
  auto last_status = std::chrono::steady_clock::now() - std::chrono::seconds(1);
  while (!stop_requested() && beliefs_node->failure().empty()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    if (fleet && std::chrono::steady_clock::now() - last_status >= std::chrono::seconds(1)) {
      last_status = std::chrono::steady_clock::now();
      nodes::RobotState state;
      state.program = ("wpca service beliefs " + o_.store.store).substr(0, 250);
      state.belief_count = beliefs_node->snapshot().size();
      state.world_frame_known = beliefs_node->state().world_frame_known;
      state.message = "serving its belief store";
      fleet->update(state);
    }
  }
  sync.reset();  // before the nodes it uses
  fleet.reset();
  int status = 0;
  if (const std::string failure = beliefs_node->failure(); !failure.empty()) {
    std::cerr << "wpca service beliefs: " << failure << "\n";
    status = 1;
  }
  const auto snapshot = beliefs_node->snapshot();
  (*services)->stop();
  if (export_beliefs(o_.store, node.robot_id, snapshot) != 0) status = 1;
  return status;
}

}  // namespace

std::unique_ptr<Command> make_service_beliefs_command() { return std::make_unique<ServiceBeliefsCommand>(); }

}  // namespace wpca::app
