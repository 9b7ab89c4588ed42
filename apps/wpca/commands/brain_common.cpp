#include "brain_common.hpp"

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <thread>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "options.hpp"
#include "signals.hpp"
#include "wpca/core/paths.hpp"
#include "wpca/robot/sim/world.hpp"
#include "wpca/wplang/compiler.hpp"

namespace wpca::app {

int default_domain() {
  if (const char* env = std::getenv("WPCA_DOMAIN"); env && *env) return std::atoi(env);
  return 0;
}

std::string default_robot_file() { return find_beside_binaries("share/wpca/examples/robots/symmbot.wp"); }

void add_domain(CLI::App& cmd, int& domain) {
  cmd.add_option("--domain", domain, "DDS domain id, 0..232 (default: $WPCA_DOMAIN, else 0)")->check(CLI::Range(0, 232))->capture_default_str();
}
void add_robot_id(CLI::App& cmd, std::string& robot_id) {
  cmd.add_option("--robot-id", robot_id, "the robot's id on DDS (default: the robot declared in --robot, e.g. symmbot)");
}
void add_source(CLI::App& cmd, SourceOptions& o) {
  cmd.add_option("recording", o.recording, "recording folder to replay (WPCA frames.json or TUM RGB-D)")->check(CLI::ExistingDirectory);
  cmd.add_option("--world", o.world, "render simulated Kinect v2 frames of this world file (.wp) instead")->check(CLI::ExistingFile);
  cmd.add_option("--world-name", o.world_name, "which world of the file (default: the first)");
  cmd.add_option("--pose", o.poses, "with --world: robot pose x,y,yaw_deg (repeatable)");
  cmd.add_option("--random", o.random_count, "with --world: add N seeded random poses inside the room")->check(CLI::Range(0, 1000));
  cmd.add_option("--seed", o.seed, "with --world: seed of the noise and the random poses (0..2^64-1)")->check(seed_validator())->capture_default_str();
  cmd.add_flag("--no-noise", o.no_noise, "with --world: ideal depth");
  cmd.add_option("--first", o.first, "recording: first frame (0-based)")->capture_default_str();
  cmd.add_option("--count", o.count, "recording: at most this many frames (0: all)")->capture_default_str();
  cmd.add_option("--stride", o.stride, "recording: every n-th frame")->check(CLI::PositiveNumber)->capture_default_str();
  cmd.add_option("--ack-timeout", o.ack_timeout_s, "seconds to wait for the store's acknowledgement before sending a frame again")
      ->check(CLI::PositiveNumber)->capture_default_str();
}
void add_store(CLI::App& cmd, StoreOptions& o) {
  cmd.add_option("--robot", o.robot_file, "robot file with the innate beliefs and queries")->check(CLI::ExistingFile)->capture_default_str();
  cmd.add_option("--store", o.store, "SQLite belief store to resume and commit to (:memory: for none)")->capture_default_str();
  cmd.add_option("--export", o.export_json, "write the final beliefs as JSON to this file on exit");
}
void add_segmenter(CLI::App& cmd, std::string& segmenter) {
  cmd.add_option("--segmenter", segmenter, app::segmenter_help())
      ->check(app::segmenter_validator())->capture_default_str();
}
void add_client(CLI::App& cmd, ClientOptions& o) {
  cmd.add_flag("--json", o.json, "print the reply as JSON");
  cmd.add_option("--max", o.max_results, "at most this many beliefs (0: up to 4096)")->capture_default_str();
  cmd.add_option("--timeout", o.timeout_s, "seconds to wait for a store")->check(CLI::PositiveNumber)->capture_default_str();
}

// --- pieces ---------------------------------------------------------------

Expected<std::unique_ptr<sensor::FrameSource>> open_source(const SourceOptions& o, const std::string& robot_file, const std::string& who) {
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
  spec.robot_path = robot_file;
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

nodes::SensorOptions sensor_options(const SourceOptions& o) {
  nodes::SensorOptions s;
  s.ack_timeout = std::chrono::milliseconds(static_cast<long>(o.ack_timeout_s * 1000));
  return s;
}

Expected<LoadedRobot> load_robot(const std::string& robot_file, const std::string& robot_id, bool executor_store) {
  auto program = lang::load_program(robot_file);
  if (!program) return program.error();
  std::string id = robot_id;
  if (id.empty())
    for (const auto& d : program->decls)
      if (std::holds_alternative<lang::RobotDecl>(d.body)) {
        id = d.name;
        break;
      }
  if (id.empty()) return Error{ErrorCode::Invalid, fmt::format("{}: declares no robot; give --robot-id", robot_file)};
  beliefs::RevisionConfig config;
  config.adopt_world_frame_on_sight = !executor_store;
  auto store = beliefs::BeliefStore::from_program(id, *program, config);
  if (!store) return store.error();
  return LoadedRobot{std::make_unique<beliefs::BeliefStore>(std::move(*store)), id};
}

std::string robot_id_or_default(const std::string& robot_file, const std::string& robot_id) {
  if (!robot_id.empty()) return robot_id;
  auto program = lang::load_program(robot_file);
  if (program)
    for (const auto& d : program->decls)
      if (std::holds_alternative<lang::RobotDecl>(d.body)) return d.name;
  return "symmbot";
}

Expected<std::unique_ptr<beliefs::BeliefDb>> open_db(const std::string& store, const std::string& robot_id) {
  if (store == kNoStore) return std::unique_ptr<beliefs::BeliefDb>();
  auto db = beliefs::BeliefDb::open(store, robot_id);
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

int export_beliefs(const StoreOptions& o, const std::string& robot_id, const std::vector<beliefs::Belief>& snapshot) {
  if (o.export_json.empty()) return 0;
  beliefs::Loaded loaded;
  if (o.store != kNoStore) {
    auto db = beliefs::BeliefDb::open(o.store, robot_id);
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
  std::ofstream out(o.export_json);
  if (!out || !beliefs::BeliefDb::export_json(loaded, out, {2}) || !out) {
    std::cerr << fmt::format("wpca: cannot write {}\n", o.export_json);
    return 1;
  }
  std::cerr << fmt::format("wpca: wrote {} beliefs to {}\n", loaded.beliefs.size(), o.export_json);
  return 0;
}

void wait_for_stop(const std::string& what, int domain) {
  std::cerr << fmt::format("{} on DDS domain {}; Ctrl-C to stop\n", what, domain);
  while (!stop_requested()) std::this_thread::sleep_for(std::chrono::milliseconds(50));
}

perception::PerceptionConfig perception_config(const std::string& segmenter) {
  perception::PerceptionConfig c;
  c.segmenter = segmenter;
  return c;
}

// --- printing beliefs ---------------------------------------------------------

namespace {

std::string summary(const beliefs::Belief& b) {
  std::string out;
  std::size_t n = 0;  // the first four numbers of the flat (wire) value
  for (double x : b.flat_value()) {
    if (n == 4) {
      out += ", ...";
      break;
    }
    out += fmt::format("{}{:.3f}", n++ ? ", " : "", x);
  }
  return "(" + out + ")";
}

std::string uncertainty_text(const beliefs::Belief& b) {
  if (!b.has_sigma()) return "-";
  std::string out;
  std::size_t n = 0;
  for (double u : b.flat_sigma()) {  // the first three numbers, as on the wire
    if (n == 3) break;
    out += fmt::format("{}{:.3g}", n++ ? ", " : "", u);
  }
  return out;
}

// A transform's translation and yaw (the fleet's world frames differ by a planar motion, §5.5.2).
std::string transform_text(const std::vector<double>& t) {
  if (t.size() != 16) return "-";
  const double yaw_deg = std::atan2(t[4], t[0]) * 180.0 / M_PI;
  return fmt::format("t=({:.3f}, {:.3f}, {:.3f}) yaw={:.1f}deg", t[3], t[7], t[11], yaw_deg);
}

}  // namespace

int print_reply(const nodes::QueryReply& reply, const std::string& asked, bool json) {
  if (json) {
    // "error" and "error_message" only when there is one (issue 21 §5).
    nlohmann::json out{{"robot", reply.robot}, {"query", asked}, {"total_matches", reply.total_matches}};
    if (reply.error != 0) {
      out["error"] = reply.error_name;
      out["error_message"] = reply.error_message;
    }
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

// `wpca beliefs --source PEER`: the beliefs adopted from PEER, with their provenance.
int print_adopted(const std::string& robot, const std::vector<beliefs::Belief>& all, const std::string& peer, bool json) {
  std::vector<const beliefs::Belief*> from;
  for (const auto& b : all)
    if (b.source_robot == peer && b.provenance.adopted()) from.push_back(&b);
  if (json) {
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

}  // namespace wpca::app
