#include "brain.hpp"

#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <thread>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "options.hpp"
#include "wpca/beliefs/persistence.hpp"
#include "wpca/beliefs/store.hpp"
#include "wpca/core/paths.hpp"
#include "wpca/nodes/fleet.hpp"
#include "wpca/nodes/nodes.hpp"
#include "wpca/robot/pose_value.hpp"
#include "wpca/sensor/source.hpp"
#include "wpca/wplang/compiler.hpp"

namespace wpca::app {

namespace {

std::atomic<bool> g_stop{false};
extern "C" void on_signal(int) { g_stop = true; }

constexpr const char* kDefaultStore = "wpca-beliefs.sqlite";
constexpr const char* kNoStore = ":memory:";

int default_domain() {
  if (const char* env = std::getenv("WPCA_DOMAIN"); env && *env) return std::atoi(env);
  return 0;
}

struct Options {
  // Every command
  int domain = default_domain();
  std::string robot_id;  // default: the robot file's robot
  // Sources (replay, service sensor)
  std::string recording, world, world_name;
  std::vector<std::string> poses;
  std::size_t random_count = 0, first = 0, count = 0, stride = 1;
  std::uint64_t seed = 1;
  bool no_noise = false;
  double ack_timeout_s = 5.0;
  // The brain's sensor (service sensor --on-actions): render on the executor's take-data actions.
  bool on_actions = false;
  std::string start;
  // service beliefs --executor: a plan adopts the world frame (state 14), not the first frame that shows one.
  bool executor_store = false;
  // service beliefs --share: serve the store to the fleet and keep it in step with every peer (issue 11 §3).
  bool share = false;
  double sync_period_s = 10.0;
  // Beliefs (replay, service beliefs)
  std::string robot_file = find_beside_binaries("share/wpca/examples/robots/symmbot.wp");
  std::string store = kDefaultStore;
  std::string export_json;
  bool exit_when_done = false;
  // Perception
  std::string segmenter = "organized";
  // Clients (beliefs, query)
  std::string query;
  bool json = false;
  std::size_t max_results = 0;
  double timeout_s = 10.0;
  // beliefs: only those adopted from this peer (fleet sharing, §5.5); read a belief store file instead of asking over DDS.
  std::string source_peer;
  std::string db_file;
};

Options g_options;
CLI::App *g_replay = nullptr, *g_service = nullptr, *g_service_sensor = nullptr, *g_service_perception = nullptr, *g_service_beliefs = nullptr,
         *g_beliefs = nullptr, *g_query = nullptr;

void add_domain(CLI::App* cmd) {
  cmd->add_option("--domain", g_options.domain, "DDS domain id, 0..232 (default: $WPCA_DOMAIN, else 0)")->check(CLI::Range(0, 232))->capture_default_str();
}
void add_robot_id(CLI::App* cmd) {
  cmd->add_option("--robot-id", g_options.robot_id, "the robot's id on DDS (default: the robot declared in --robot, e.g. symmbot)");
}
void add_source(CLI::App* cmd) {
  cmd->add_option("recording", g_options.recording, "recording folder to replay (WPCA frames.json or TUM RGB-D)")->check(CLI::ExistingDirectory);
  cmd->add_option("--world", g_options.world, "render simulated Kinect v2 frames of this world file (.wp) instead")->check(CLI::ExistingFile);
  cmd->add_option("--world-name", g_options.world_name, "which world of the file (default: the first)");
  cmd->add_option("--pose", g_options.poses, "with --world: robot pose x,y,yaw_deg (repeatable)");
  cmd->add_option("--random", g_options.random_count, "with --world: add N seeded random poses inside the room")->check(CLI::Range(0, 1000));
  cmd->add_option("--seed", g_options.seed, "with --world: seed of the noise and the random poses (0..2^64-1)")->check(seed_validator())->capture_default_str();
  cmd->add_flag("--no-noise", g_options.no_noise, "with --world: ideal depth");
  cmd->add_option("--first", g_options.first, "recording: first frame (0-based)")->capture_default_str();
  cmd->add_option("--count", g_options.count, "recording: at most this many frames (0: all)")->capture_default_str();
  cmd->add_option("--stride", g_options.stride, "recording: every n-th frame")->check(CLI::PositiveNumber)->capture_default_str();
  cmd->add_option("--ack-timeout", g_options.ack_timeout_s, "seconds to wait for the store's acknowledgement before sending a frame again")
      ->check(CLI::PositiveNumber)->capture_default_str();
}
void add_store(CLI::App* cmd) {
  cmd->add_option("--robot", g_options.robot_file, "robot file with the innate beliefs and queries")->check(CLI::ExistingFile)->capture_default_str();
  cmd->add_option("--store", g_options.store, "SQLite belief store to resume and commit to (:memory: for none)")->capture_default_str();
  cmd->add_option("--export", g_options.export_json, "write the final beliefs as JSON to this file on exit");
}
void add_perception(CLI::App* cmd) {
  cmd->add_option("--segmenter", g_options.segmenter, "organized (fast, default) or ransac (PCL)")
      ->check(CLI::IsMember({"organized", "ransac"}))->capture_default_str();
}
void add_client(CLI::App* cmd) {
  cmd->add_flag("--json", g_options.json, "print the reply as JSON");
  cmd->add_option("--max", g_options.max_results, "at most this many beliefs (0: up to 4096)")->capture_default_str();
  cmd->add_option("--timeout", g_options.timeout_s, "seconds to wait for a store")->check(CLI::PositiveNumber)->capture_default_str();
}

void install_signal_handlers() {
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
}

// --- pieces ---------------------------------------------------------------

Expected<std::unique_ptr<sensor::FrameSource>> open_source(const std::string& who) {
  const Options& o = g_options;
  if (o.recording.empty() == o.world.empty())
    return Error{ErrorCode::Invalid, fmt::format("{}: give a recording folder or --world FILE (one of them)", who)};
  if (!o.recording.empty()) {
    sensor::RecordingSpec spec{o.recording, {}};
    spec.range.first = o.first;
    if (o.count > 0) spec.range.count = o.count;
    spec.range.stride = o.stride;
    return sensor::open_source(spec);
  }
  sensor::SimSpec spec;
  spec.world_path = o.world;
  spec.world_name = o.world_name;
  spec.robot_path = o.robot_file;
  spec.seed = o.seed;
  spec.noise = !o.no_noise;
  for (const auto& text : o.poses) {
    auto pose = sensor::parse_pose(text);
    if (!pose) return Error{ErrorCode::Invalid, fmt::format("{}: --pose '{}' must be x,y,yaw_deg (finite metres, degrees)", who, text)};
    spec.poses.push_back(*pose);
  }
  if (o.random_count > 0) {
    auto world = robot::sim::World::load(o.world, o.world_name);
    if (!world) return world.error();
    const auto extra = sensor::random_poses(*world, o.random_count, o.seed);
    spec.poses.insert(spec.poses.end(), extra.begin(), extra.end());
  }
  if (spec.poses.empty()) return Error{ErrorCode::Invalid, fmt::format("{}: --world needs --pose x,y,yaw_deg or --random N", who)};
  return sensor::open_source(spec);
}

struct LoadedRobot {
  std::unique_ptr<beliefs::BeliefStore> store;
  std::string robot_id;
};

Expected<LoadedRobot> load_robot() {
  auto program = lang::load_program(g_options.robot_file);
  if (!program) return program.error();
  std::string id = g_options.robot_id;
  if (id.empty())
    for (const auto& d : program->decls)
      if (std::holds_alternative<lang::RobotDecl>(d.body)) {
        id = d.name;
        break;
      }
  if (id.empty()) return Error{ErrorCode::Invalid, fmt::format("{}: declares no robot; give --robot-id", g_options.robot_file)};
  beliefs::RevisionConfig config;
  config.adopt_world_frame_on_sight = !g_options.executor_store;
  auto store = beliefs::BeliefStore::from_program(id, *program, config);
  if (!store) return store.error();
  return LoadedRobot{std::make_unique<beliefs::BeliefStore>(std::move(*store)), id};
}

std::string robot_id_or_default() {
  if (!g_options.robot_id.empty()) return g_options.robot_id;
  auto program = lang::load_program(g_options.robot_file);
  if (program)
    for (const auto& d : program->decls)
      if (std::holds_alternative<lang::RobotDecl>(d.body)) return d.name;
  return "symmbot";
}

Expected<std::unique_ptr<beliefs::BeliefDb>> open_db(const std::string& robot_id) {
  if (g_options.store == kNoStore) return std::unique_ptr<beliefs::BeliefDb>();
  auto db = beliefs::BeliefDb::open(g_options.store, robot_id);
  if (!db) return db.error();
  return std::make_unique<beliefs::BeliefDb>(std::move(*db));
}

void print_frame(const nodes::BeliefsProgress& p, std::size_t total_frames) {
  if (!p.rejected.empty()) {
    std::cout << fmt::format("rejected: {}\n", p.rejected) << std::flush;
    return;
  }
  const std::string of = total_frames > 0 ? fmt::format("/{}", total_frames) : "";
  if (p.duplicate) {
    std::cout << fmt::format("frame {}{}: already committed, acknowledged again\n", p.seq, of) << std::flush;
    return;
  }
  std::cout << fmt::format("frame {}{}: {} WPs in -> {} added, {} merged, {} removed, {} updated; {} beliefs{}\n", p.seq, of, p.wps_in, p.added,
                           p.merged, p.removed, p.updated, p.total, p.world_frame_known ? "; world frame known" : "")
            << std::flush;
}

int export_beliefs(const std::string& robot_id, const std::vector<beliefs::Belief>& snapshot) {
  if (g_options.export_json.empty()) return 0;
  beliefs::Loaded loaded;
  if (g_options.store != kNoStore) {
    auto db = beliefs::BeliefDb::open(g_options.store, robot_id);
    if (!db) {
      std::cerr << "wpca: " << db.error().message << "\n";
      return 1;
    }
    auto l = db->load();
    if (!l) {
      std::cerr << "wpca: " << l.error().message << "\n";
      return 1;
    }
    loaded = std::move(*l);
  } else {
    loaded.robot = robot_id;
    loaded.beliefs = snapshot;
  }
  std::ofstream out(g_options.export_json);
  if (!out || !beliefs::BeliefDb::export_json(loaded, out, {2}) || !out) {
    std::cerr << fmt::format("wpca: cannot write {}\n", g_options.export_json);
    return 1;
  }
  std::cerr << fmt::format("wpca: wrote {} beliefs to {}\n", loaded.beliefs.size(), g_options.export_json);
  return 0;
}

void wait_for_stop(const std::string& what) {
  std::cerr << fmt::format("{} on DDS domain {}; Ctrl-C to stop\n", what, g_options.domain);
  while (!g_stop) std::this_thread::sleep_for(std::chrono::milliseconds(50));
}

perception::PerceptionConfig perception_config() {
  perception::PerceptionConfig c;
  c.segmenter = g_options.segmenter == "ransac" ? perception::Segmenter::Ransac : perception::Segmenter::Organized;
  return c;
}

nodes::SensorOptions sensor_options() {
  nodes::SensorOptions s;
  s.ack_timeout = std::chrono::milliseconds(static_cast<long>(g_options.ack_timeout_s * 1000));
  return s;
}

// --- commands ---------------------------------------------------------------

int run_replay() {
  auto robot = load_robot();
  if (!robot) return std::cerr << "wpca replay: " << robot.error().to_string() << "\n", 1;
  auto source = open_source("wpca replay");
  if (!source) return std::cerr << "wpca replay: " << source.error().message << "\n", 1;
  auto db = open_db(robot->robot_id);
  if (!db) return std::cerr << "wpca replay: " << db.error().message << "\n", 1;
  const std::size_t total = (*source)->size();
  std::cerr << fmt::format("wpca replay: {} ({} frames) -> perception -> beliefs of '{}' ({}), DDS domain {}\n", (*source)->describe(), total,
                           robot->robot_id, g_options.store, g_options.domain);
  const nodes::NodeOptions node{g_options.domain, robot->robot_id};
  auto beliefs_node = nodes::BeliefsNode::start(node, std::move(robot->store), std::move(*db), [total](const nodes::BeliefsProgress& p) { print_frame(p, total); });
  if (!beliefs_node) return std::cerr << "wpca replay: " << beliefs_node.error().message << "\n", 1;
  if (const auto resumed = (*beliefs_node)->last_seq(); resumed > 0)
    std::cerr << fmt::format("wpca replay: {} already holds frames 1..{}; they are skipped (another --store starts over)\n", g_options.store,
                             resumed);
  auto perception_node = nodes::PerceptionNode::start(node, perception_config());
  if (!perception_node) return std::cerr << "wpca replay: " << perception_node.error().message << "\n", 1;
  auto sensor_node = nodes::SensorNode::start(node, std::move(*source), sensor_options());
  if (!sensor_node) return std::cerr << "wpca replay: " << sensor_node.error().message << "\n", 1;
  auto sent = (*sensor_node)->wait_done([&] { return g_stop.load() || !(*beliefs_node)->failure().empty(); });
  int status = 0;
  if (const std::string failure = (*beliefs_node)->failure(); !failure.empty()) {
    std::cerr << "wpca replay: " << failure << "\n";
    status = 1;
  } else if (!sent) {
    std::cerr << "wpca replay: " << sent.error().message << "\n";
    status = g_stop ? 0 : 1;
  } else {
    std::cerr << fmt::format("wpca replay: {} frames replayed, the store is at frame {}\n", *sent, (*beliefs_node)->last_seq());
    if (!g_options.exit_when_done && !g_stop) wait_for_stop("wpca replay: answering shape queries");
  }
  sensor_node->reset();
  perception_node->reset();
  const auto snapshot = (*beliefs_node)->snapshot();
  beliefs_node->reset();
  if (export_beliefs(node.robot_id, snapshot) != 0) status = 1;
  return status;
}

// The brain's sensor: frames when the executor asks (ACTION_TAKE_DATA), at
// the pose the motion service reports.
int run_service_sensor_on_actions() {
  const Options& o = g_options;
  if (o.world.empty()) return std::cerr << "wpca service sensor: --on-actions needs --world FILE\n", 1;
  auto world = robot::sim::World::load(o.world, o.world_name);
  if (!world) return std::cerr << "wpca service sensor: " << world.error().message << "\n", 1;
  nodes::SimRobotSpec spec;
  spec.world_path = o.world;
  spec.world_name = o.world_name;
  spec.seed = o.seed;
  spec.noise = !o.no_noise;
  auto mount = robot::load_camera_pose(o.robot_file);
  if (!mount) return std::cerr << "wpca service sensor: " << mount.error().message << "\n", 1;
  spec.robot_T_camera = *mount;
  if (!o.start.empty()) {
    auto p = sensor::parse_pose(o.start);
    if (!p) return std::cerr << fmt::format("wpca service sensor: --start '{}' must be x,y,yaw_deg\n", o.start), 1;
    spec.start = *p;
  } else {
    const auto poses = sensor::random_poses(*world, 1, o.seed);
    if (poses.empty()) return std::cerr << "wpca service sensor: no free start pose\n", 1;
    spec.start = poses.front();
  }
  const nodes::NodeOptions node{o.domain, robot_id_or_default()};
  auto sensor_node = nodes::SimSensorNode::start(node, spec);
  if (!sensor_node) return std::cerr << "wpca service sensor: " << sensor_node.error().message << "\n", 1;
  wait_for_stop(fmt::format("wpca service sensor: simulated Kinect of '{}' in world '{}', rendering on the executor's actions", node.robot_id,
                            world->name()));
  return 0;
}

int run_service_sensor() {
  if (g_options.on_actions) return run_service_sensor_on_actions();
  auto source = open_source("wpca service sensor");
  if (!source) return std::cerr << "wpca service sensor: " << source.error().message << "\n", 1;
  const nodes::NodeOptions node{g_options.domain, robot_id_or_default()};
  std::cerr << fmt::format("wpca service sensor: {} ({} frames) as robot '{}', DDS domain {}\n", (*source)->describe(), (*source)->size(),
                           node.robot_id, node.domain_id);
  auto sensor_node = nodes::SensorNode::start(node, std::move(*source), sensor_options(), [](const nodes::SensorProgress& p) {
    std::cout << fmt::format("frame {}/{} sent{}\n", p.seq, p.total, p.resends > 0 ? fmt::format(" ({} resends)", p.resends) : "") << std::flush;
  });
  if (!sensor_node) return std::cerr << "wpca service sensor: " << sensor_node.error().message << "\n", 1;
  auto sent = (*sensor_node)->wait_done([] { return g_stop.load(); });
  if (!sent) return std::cerr << "wpca service sensor: " << sent.error().message << "\n", g_stop ? 0 : 1;
  std::cerr << fmt::format("wpca service sensor: {} frames acknowledged\n", *sent);
  return 0;
}

int run_service_perception() {
  const nodes::NodeOptions node{g_options.domain, robot_id_or_default()};
  auto perception_node = nodes::PerceptionNode::start(node, perception_config(), [](const nodes::PerceptionProgress& p) {
    if (!p.rejected.empty()) std::cout << fmt::format("frame {} rejected: {}\n", p.seq, p.rejected) << std::flush;
    else
      std::cout << fmt::format("frame {}: {} planes, {} lines, {} points{}\n", p.seq, p.planes, p.lines, p.points, p.world_frame ? ", world frame" : "")
                << std::flush;
  });
  if (!perception_node) return std::cerr << "wpca service perception: " << perception_node.error().message << "\n", 1;
  wait_for_stop(fmt::format("wpca service perception: robot '{}'", node.robot_id));
  return 0;
}

int run_service_beliefs() {
  auto robot = load_robot();
  if (!robot) return std::cerr << "wpca service beliefs: " << robot.error().to_string() << "\n", 1;
  auto db = open_db(robot->robot_id);
  if (!db) return std::cerr << "wpca service beliefs: " << db.error().message << "\n", 1;
  const nodes::NodeOptions node{g_options.domain, robot->robot_id};
  auto beliefs_node = nodes::BeliefsNode::start(node, std::move(robot->store), std::move(*db), [](const nodes::BeliefsProgress& p) { print_frame(p, 0); });
  if (!beliefs_node) return std::cerr << "wpca service beliefs: " << beliefs_node.error().message << "\n", 1;
  std::cerr << fmt::format("wpca service beliefs: store of '{}' ({}) at frame {}\n", node.robot_id, g_options.store, (*beliefs_node)->last_seq());
  std::cerr << fmt::format("wpca service beliefs: revising WP sets and answering shape queries on DDS domain {}; Ctrl-C to stop\n", node.domain_id);
  // --share: the fleet (its heartbeat says what the store knows) and the synchronisation with each peer.
  std::unique_ptr<nodes::FleetNode> fleet;
  std::unique_ptr<nodes::FleetSync> sync;
  if (g_options.share) {
    auto* store = beliefs_node->get();
    auto f = nodes::FleetNode::start(
        node, {}, [store](const std::string& query) { return store->belief_set(query); },
        [](const nodes::FleetEvent& e) {
          std::cout << fmt::format("fleet: {} {}{}\n", e.robot, nodes::fleet_event_name(e.kind), e.detail.empty() ? "" : " (" + e.detail + ")")
                    << std::flush;
        });
    if (!f) return std::cerr << "wpca service beliefs: --share: " << f.error().message << "\n", 1;
    fleet = std::move(*f);
    nodes::SyncOptions so;
    so.period = std::chrono::milliseconds(static_cast<long long>(g_options.sync_period_s * 1000));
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
                             g_options.sync_period_s);
  }
  auto last_status = std::chrono::steady_clock::now() - std::chrono::seconds(1);
  while (!g_stop && (*beliefs_node)->failure().empty()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    if (fleet && std::chrono::steady_clock::now() - last_status >= std::chrono::seconds(1)) {
      last_status = std::chrono::steady_clock::now();
      nodes::RobotState state;
      state.program = ("wpca service beliefs " + g_options.store).substr(0, 250);
      state.belief_count = (*beliefs_node)->snapshot().size();
      state.world_frame_known = (*beliefs_node)->state().world_frame_known;
      state.message = "serving its belief store";
      fleet->update(state);
    }
  }
  sync.reset();  // before the nodes it uses
  fleet.reset();
  int status = 0;
  if (const std::string failure = (*beliefs_node)->failure(); !failure.empty()) {
    std::cerr << "wpca service beliefs: " << failure << "\n";
    status = 1;
  }
  const auto snapshot = (*beliefs_node)->snapshot();
  beliefs_node->reset();
  if (export_beliefs(node.robot_id, snapshot) != 0) status = 1;
  return status;
}

std::string summary(const beliefs::Belief& b) {
  std::string out;
  const std::size_t n = std::min<std::size_t>(b.value.size(), 4);
  for (std::size_t i = 0; i < n; ++i) out += fmt::format("{}{:.3f}", i ? ", " : "", b.value[i]);
  if (b.value.size() > n) out += ", ...";
  return "(" + out + ")";
}

std::string uncertainty_text(const beliefs::Belief& b) {
  if (b.uncertainty.empty()) return "-";
  std::string out;
  for (std::size_t i = 0; i < b.uncertainty.size() && i < 3; ++i) out += fmt::format("{}{:.3g}", i ? ", " : "", b.uncertainty[i]);
  return out;
}

int print_reply(const nodes::QueryReply& reply, const std::string& asked) {
  if (g_options.json) {
    nlohmann::json out{{"robot", reply.robot}, {"query", asked}, {"error", reply.error_name}, {"error_message", reply.error_message},
                       {"total_matches", reply.total_matches}};
    nlohmann::json list = nlohmann::json::array();
    for (const auto& b : reply.matches) list.push_back(beliefs::to_json(b));
    out["matches"] = std::move(list);
    std::cout << out.dump(2) << "\n";
  } else if (reply.error == 0) {
    std::cout << fmt::format("{} of robot '{}': {} match{}{}\n", asked, reply.robot, reply.total_matches, reply.total_matches == 1 ? "" : "es",
                             reply.matches.size() < reply.total_matches ? fmt::format(" ({} shown)", reply.matches.size()) : "");
    if (!reply.matches.empty()) std::cout << fmt::format("{:>5}  {:<11}  {:<18}  {:<5}  {:>4}  {:<16}  {}\n", "id", "type", "name", "frame", "obs", "uncertainty", "wp");
    for (const auto& b : reply.matches)
      std::cout << fmt::format("{:>5}  {:<11}  {:<18}  {:<5}  {:>4}  {:<16}  {}  {}\n", b.id, beliefs::type_name(b.type), b.name,
                               b.frame == beliefs::Frame::World ? "world" : "robot", b.observations, uncertainty_text(b), b.wp, summary(b));
  } else {
    std::cerr << fmt::format("wpca: {} from robot '{}': {}\n", reply.error_name, reply.robot, reply.error_message);
  }
  return reply.error == 0 ? 0 : 1;
}

// A transform's translation and yaw (the fleet's world frames differ by a planar motion, §5.5.2).
std::string transform_text(const std::vector<double>& t) {
  if (t.size() != 16) return "-";
  const double yaw_deg = std::atan2(t[4], t[0]) * 180.0 / M_PI;
  return fmt::format("t=({:.3f}, {:.3f}, {:.3f}) yaw={:.1f}deg", t[3], t[7], t[11], yaw_deg);
}

// `wpca beliefs --source PEER`: the beliefs adopted from PEER, with their provenance.
int print_adopted(const std::string& robot, const std::vector<beliefs::Belief>& all, const std::string& peer) {
  std::vector<const beliefs::Belief*> from;
  for (const auto& b : all)
    if (b.source_robot == peer && b.provenance.adopted()) from.push_back(&b);
  if (g_options.json) {
    nlohmann::json list = nlohmann::json::array();
    for (const auto* b : from) list.push_back(beliefs::to_json(*b));
    std::cout << nlohmann::json{{"robot", robot}, {"source", peer}, {"beliefs", std::move(list)}}.dump(2) << "\n";
    return 0;
  }
  std::cout << fmt::format("beliefs of robot '{}' adopted from '{}': {}\n", robot, peer, from.size());
  if (!from.empty())
    std::cout << fmt::format("{:>5}  {:<11}  {:>9}  {:>7}  {:<16}  {:<40}  {:<16}  {}\n", "id", "type", "source_id", "src_rev", "uncertainty",
                             "transform (own_world_T_source_world)", "transform sigma", "wp");
  for (const auto* b : from) {
    const auto& p = b->provenance;
    std::cout << fmt::format("{:>5}  {:<11}  {:>9}  {:>7}  {:<16}  {:<40}  {:<16}  {}\n", b->id, beliefs::type_name(b->type), p.source_id,
                             p.source_revision, uncertainty_text(*b), transform_text(p.transform),
                             fmt::format("{:.3g} m, {:.3g} rad", p.transform_sigma_m, p.transform_sigma_rad), b->wp);
  }
  return 0;
}

// `wpca beliefs --db FILE`: the store on disk, no DDS (the file's own robot unless --robot-id).
int run_db_beliefs() {
  auto db = g_options.robot_id.empty() ? beliefs::BeliefDb::open_existing(g_options.db_file)
                                       : beliefs::BeliefDb::open(g_options.db_file, g_options.robot_id);
  if (!db) return std::cerr << "wpca beliefs: " << db.error().message << "\n", 2;
  auto loaded = db->load();
  if (!loaded) return std::cerr << "wpca beliefs: " << loaded.error().message << "\n", 2;
  if (!g_options.source_peer.empty()) return print_adopted(loaded->robot, loaded->beliefs, g_options.source_peer);
  nodes::QueryReply reply;
  reply.robot = loaded->robot;
  reply.error_name = "QUERY_OK";
  reply.total_matches = loaded->beliefs.size();
  reply.matches = std::move(loaded->beliefs);
  if (g_options.max_results > 0 && reply.matches.size() > g_options.max_results) reply.matches.resize(g_options.max_results);
  return print_reply(reply, "*");
}

int run_client(const std::string& text) {
  auto client = nodes::QueryClient::create(g_options.domain);
  if (!client) return std::cerr << "wpca: " << client.error().message << "\n", 2;
  auto reply = (*client)->query(text, g_options.robot_id, std::chrono::milliseconds(static_cast<long>(g_options.timeout_s * 1000)),
                                static_cast<std::uint32_t>(g_options.max_results));
  if (!reply) return std::cerr << "wpca: " << reply.error().message << "\n", 2;
  if (!g_options.source_peer.empty() && reply->error == 0) return print_adopted(reply->robot, reply->matches, g_options.source_peer);
  return print_reply(*reply, text);
}

}  // namespace

CLI::App* add_brain_commands(CLI::App& app) {
  g_replay = app.add_subcommand("replay",
                                "replay a recording (or simulated frames of --world) through sensor -> perception -> beliefs over DDS in one "
                                "process, print a line per frame, then answer shape queries until Ctrl-C");
  add_source(g_replay);
  add_store(g_replay);
  add_perception(g_replay);
  add_domain(g_replay);
  add_robot_id(g_replay);
  g_replay->add_flag("--exit-when-done", g_options.exit_when_done, "exit once every frame is in the store instead of answering queries");

  g_service = app.add_subcommand("service", "run one service as its own process (the same DDS topics as `wpca replay`)");
  g_service->require_subcommand(1);
  g_service_sensor = g_service->add_subcommand("sensor", "publish depth frames of a recording or a simulated world, in lockstep with the store");
  add_source(g_service_sensor);
  g_service_sensor->add_option("--robot", g_options.robot_file, "robot file (its robot name is the default --robot-id; its mount for --world)")
      ->check(CLI::ExistingFile)->capture_default_str();
  g_service_sensor->add_flag("--on-actions", g_options.on_actions,
                             "with --world: render a frame on each take-data action of a plan executor (`wpca service executor`), at the pose "
                             "the motion service reports, instead of replaying --pose/--random");
  g_service_sensor->add_option("--start", g_options.start, "with --on-actions: the start pose x,y,yaw_deg (default: random by --seed; give the motion service the same)");
  add_domain(g_service_sensor);
  add_robot_id(g_service_sensor);
  g_service_perception = g_service->add_subcommand("perception", "turn depth frames into WP sets (planes, lines, points, the world frame)");
  add_perception(g_service_perception);
  g_service_perception->add_option("--robot", g_options.robot_file, "robot file (its robot name is the default --robot-id)")
      ->check(CLI::ExistingFile)->capture_default_str();
  add_domain(g_service_perception);
  add_robot_id(g_service_perception);
  g_service_beliefs = g_service->add_subcommand("beliefs", "the belief store: revise WP sets, persist, answer shape queries");
  add_store(g_service_beliefs);
  g_service_beliefs->add_flag("--executor", g_options.executor_store,
                              "a plan executor drives this store: its plan adopts the world frame (Find World Frame state 14) instead of the "
                              "first frame that shows one");
  g_service_beliefs->add_flag("--share", g_options.share,
                              "join the fleet: serve this store to peers and keep it in step with every peer that knows its world frame "
                              "(one world frame for the fleet); outages and restarts are resynchronised");
  g_service_beliefs->add_option("--sync-period", g_options.sync_period_s, "with --share: seconds between resynchronisations with each peer")
      ->check(CLI::PositiveNumber)->capture_default_str();
  add_domain(g_service_beliefs);
  add_robot_id(g_service_beliefs);

  g_beliefs = app.add_subcommand("beliefs", "print the beliefs of a running store (another process, over DDS)");
  add_client(g_beliefs);
  add_domain(g_beliefs);
  g_beliefs->add_option("--robot-id", g_options.robot_id, "whose store (default: the first to answer; with --db: the file's robot)");
  g_beliefs->add_option("--source", g_options.source_peer,
                        "only the beliefs adopted from this peer robot (fleet sharing), with their provenance: source id, revision, transform");
  g_beliefs->add_option("--db", g_options.db_file, "read this belief store file (SQLite) instead of asking a running store over DDS")
      ->check(CLI::ExistingFile);

  g_query = app.add_subcommand("query", "ask a running store a shape query: a WP pattern, a pattern with `where`, or a named query");
  g_query->add_option("query", g_options.query, "e.g. 'e wr [R x R] wr Z3' (corners), 'e wr R2 where normal perp gravity' (walls), walls")->required();
  add_client(g_query);
  add_domain(g_query);
  g_query->add_option("--robot-id", g_options.robot_id, "whose store (default: the first to answer)");
  return g_service;
}

int run_brain() {
  if (!g_replay) return -1;
  install_signal_handlers();
  if (g_replay->parsed()) return run_replay();
  if (g_service_sensor->parsed()) return run_service_sensor();
  if (g_service_perception->parsed()) return run_service_perception();
  if (g_service_beliefs->parsed()) return run_service_beliefs();
  if (g_beliefs->parsed()) return g_options.db_file.empty() ? run_client("*") : run_db_beliefs();
  if (g_query->parsed()) return run_client(g_options.query);
  return -1;
}

}  // namespace wpca::app
