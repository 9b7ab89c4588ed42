// `wpca replay`: sensor -> perception -> beliefs over DDS in one process, a
// line per frame, then shape queries answered until Ctrl-C (--exit-when-done).
#include <iostream>

#include <fmt/format.h>

#include "brain_common.hpp"
#include "registry.hpp"
#include "signals.hpp"
#include "wpca/nodes/beliefs_node.hpp"
#include "wpca/robot/robot.hpp"

namespace wpca::app {

namespace {

struct ReplayOptions {
  SourceOptions source;
  StoreOptions store;
  std::string segmenter = "organized";
  int domain = default_domain();
  std::string robot_id;
  bool exit_when_done = false;
};

class ReplayCommand final : public Command {
 public:
  std::string name() const override { return "replay"; }
  std::string summary() const override {
    return "replay a recording (or simulated frames of --world) through sensor -> perception -> beliefs over DDS in one process, print a line "
           "per frame, then answer shape queries until Ctrl-C";
  }
  void configure(CLI::App& cmd) override {
    add_source(cmd, o_.source);
    add_store(cmd, o_.store);
    add_segmenter(cmd, o_.segmenter);
    add_domain(cmd, o_.domain);
    add_robot_id(cmd, o_.robot_id);
    cmd.add_flag("--exit-when-done", o_.exit_when_done, "exit once every frame is in the store instead of answering queries");
  }
  bool handles_stop_signals() const override { return true; }
  int run(const AppOptions&) override;

 private:
  ReplayOptions o_;
};

int ReplayCommand::run(const AppOptions&) {
  auto loaded = load_robot(o_.store.robot_file, o_.robot_id, false);
  if (!loaded) return std::cerr << "wpca replay: " << loaded.error().to_string() << "\n", 1;
  auto source = open_source(o_.source, o_.store.robot_file, "wpca replay");
  if (!source) return std::cerr << "wpca replay: " << source.error().message << "\n", 1;
  auto db = open_db(o_.store.store, loaded->robot_id);
  if (!db) return std::cerr << "wpca replay: " << db.error().message << "\n", 1;
  const std::size_t total = (*source)->size();
  std::cerr << fmt::format("wpca replay: {} ({} frames) -> perception -> beliefs of '{}' ({}), DDS domain {}\n", (*source)->describe(), total,
                           loaded->robot_id, o_.store.store, o_.domain);
  const nodes::NodeOptions node{o_.domain, loaded->robot_id};
  robot::RobotConfig config;
  config.node = node;
  config.perception = perception_config(o_.segmenter);
  config.open_store = [&]() -> Expected<robot::StoreParts> { return robot::StoreParts{std::move(loaded->store), std::move(*db)}; };
  config.on_revision = [total](const nodes::BeliefsProgress& p) { print_frame(p, total); };
  config.frames = std::move(*source);
  config.frame_options = sensor_options(o_.source);
  auto services = robot::make_robot(std::move(config));
  if (!services) return std::cerr << "wpca replay: " << services.error().message << "\n", 1;
  nodes::BeliefsNode* const beliefs_node = (*services)->beliefs();
  if (const auto resumed = beliefs_node->last_seq(); resumed > 0)
    std::cerr << fmt::format("wpca replay: {} already holds frames 1..{}; they are skipped (another --store starts over)\n", o_.store.store,
                             resumed);
  auto sent = (*services)->frames()->wait_done([&] { return stop_requested() || !beliefs_node->failure().empty(); });
  int status = 0;
  if (const std::string failure = beliefs_node->failure(); !failure.empty()) {
    std::cerr << "wpca replay: " << failure << "\n";
    status = 1;
  } else if (!sent) {
    std::cerr << "wpca replay: " << sent.error().message << "\n";
    status = stop_requested() ? 0 : 1;
  } else {
    std::cerr << fmt::format("wpca replay: {} frames replayed, the store is at frame {}\n", *sent, beliefs_node->last_seq());
    if (!o_.exit_when_done && !stop_requested()) wait_for_stop("wpca replay: answering shape queries", o_.domain);
  }
  (*services)->stop_inputs();
  const auto snapshot = beliefs_node->snapshot();
  (*services)->stop();
  if (export_beliefs(o_.store, node.robot_id, snapshot) != 0) status = 1;
  return status;
}

}  // namespace

std::unique_ptr<Command> make_replay_command() { return std::make_unique<ReplayCommand>(); }

}  // namespace wpca::app
