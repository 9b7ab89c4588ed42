// `wpca run FILE.wp`: every service of one simulated robot in one process,
// the plan executor choosing by goals (thesis §3.6.2 Algorithm 2; README
// "Running plans"); --resume, --overwrite, --join (§5.5.1), exit statuses.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <stdexcept>
#include <thread>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "brain_common.hpp"
#include "options.hpp"
#include "registry.hpp"
#include "run_common.hpp"
#include "signals.hpp"
#include "report.hpp"
#include "wpca/beliefs/persistence.hpp"
#include "wpca/beliefs/store.hpp"
#include "wpca/core/paths.hpp"
#include "wpca/executor/executor.hpp"
#include "wpca/nodes/beliefs_node.hpp"
#include "wpca/nodes/executor_node.hpp"
#include "wpca/nodes/fleet_node.hpp"
#include "wpca/nodes/motion_node.hpp"
#include "wpca/nodes/sim_robot_spec.hpp"
#include "wpca/robot/robot.hpp"
#include "wpca/robot/sim/free_floor.hpp"
#include "wpca/mapping/floor_map.hpp"
#include "wpca/sharing/matching.hpp"
#include "wpca/sensor/source.hpp"

namespace wpca::app {

namespace {

namespace fs = std::filesystem;

constexpr const char* kRunFormat = "wpca-run";
constexpr int kRunVersion = 2;  // 2: the intention, the trajectories and the world frame in the simulator (issue 19)

struct RunOptions {
  std::string program;
  std::string plan;
  SimOptions sim;
  std::string out = "wpca-run";
  std::string resume;
  bool overwrite = false;
  std::uint64_t max_cycles = 400;
  int domain = default_domain();
  std::string robot_id;
  double ack_timeout_s = 5.0;
  double liveness_s = 3.0;
  // Fleet sharing (issue 10): keep serving the beliefs this long after the
  // plan ends; join a peer's world frame (thesis §5.5.1).
  double serve_for_s = 0.0;
  std::string join;
  // Floor mapping (thesis §5.3.9): software walls, "x1,y1,x2,y2" in the world frame (m).
  std::vector<std::string> virtual_walls;
  // Plane segmentation (thesis §3.6.3): "organized" (pixel-based, Tables
  // 5.3-5.4) or "ransac" (Tables 5.1-5.2); --resume keeps the saved run's.
  std::string segmenter = perception::PerceptionConfig{}.segmenter;
};

// "x1,y1,x2,y2" (metres): a virtual wall; an Error names what is wrong.
Expected<std::array<double, 4>> parse_virtual_wall(const std::string& text) {
  std::array<double, 4> out{};
  std::size_t at = 0;
  for (int i = 0; i < 4; ++i) {
    const std::size_t comma = text.find(',', at);
    const std::string part = text.substr(at, i < 3 ? comma - at : std::string::npos);
    if ((i < 3 && comma == std::string::npos) || part.empty())
      return Error{ErrorCode::Invalid, fmt::format("--virtual-wall '{}': want four numbers x1,y1,x2,y2 (metres, world frame)", text)};
    char* end = nullptr;
    out[static_cast<std::size_t>(i)] = std::strtod(part.c_str(), &end);
    if (end != part.c_str() + part.size() || !std::isfinite(out[static_cast<std::size_t>(i)]) || std::abs(out[static_cast<std::size_t>(i)]) > 1e4)
      return Error{ErrorCode::Invalid, fmt::format("--virtual-wall '{}': '{}' is not a coordinate in metres", text, part)};
    at = comma + 1;
  }
  if (std::hypot(out[2] - out[0], out[3] - out[1]) < 0.05)
    return Error{ErrorCode::Invalid, fmt::format("--virtual-wall '{}': its two ends are the same point", text)};
  return out;
}

constexpr const char* kExitHelp =
    "Exit status: 0 the program finished (terminated, or the --plan done); 1 the program failed (a plan's skills, no goal applies) "
    "or the run was refused at start (does not compile, no such --plan, an --out that holds a run, a start pose that is not free, "
    "a DDS or security refusal: nothing is created or changed); 2 command-line usage (an option out of range); 3 ambiguous "
    "world-frame match (--join); 4 --max-cycles reached; 5 a service is gone; 130 interrupted (Ctrl-C; 143 on SIGTERM: the beliefs and "
    "run.json are saved, continue with --resume).";

bool finished(const std::string& finish) { return finish == executor::finish_name(executor::Finish::Terminated) || finish == executor::finish_name(executor::Finish::PlanDone); }

// --- the saved run (resume) ------------------------------------------------------

nlohmann::json pose_json(const robot::sim::Pose2& p) { return {{"x_m", p.x_m}, {"y_m", p.y_m}, {"yaw_deg", p.yaw_rad * 180.0 / M_PI}}; }
robot::sim::Pose2 pose_of(const nlohmann::json& j) {
  return {j.at("x_m").get<double>(), j.at("y_m").get<double>(), j.at("yaw_deg").get<double>() * M_PI / 180.0};
}

// A trajectory row: the cycle and the pose after it (TUM order: t x y z qx qy qz qw, t the cycle).
struct Row {
  std::uint64_t seq = 0;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
};
nlohmann::json rows_json(const std::vector<Row>& rows) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& r : rows) {
    const Eigen::Quaterniond q(r.pose.linear());
    const Eigen::Vector3d t = r.pose.translation();
    a.push_back({r.seq, t.x(), t.y(), t.z(), q.x(), q.y(), q.z(), q.w()});
  }
  return a;
}
std::vector<Row> rows_of(const nlohmann::json& a) {
  std::vector<Row> rows;
  for (const auto& r : a) {
    if (!r.is_array() || r.size() != 8) throw std::invalid_argument("a trajectory row must be [cycle, x, y, z, qx, qy, qz, qw]");
    Row row;
    row.seq = r[0].get<std::uint64_t>();
    row.pose = Eigen::Isometry3d::Identity();
    row.pose.linear() = Eigen::Quaterniond(r[7].get<double>(), r[4].get<double>(), r[5].get<double>(), r[6].get<double>()).normalized().toRotationMatrix();
    row.pose.translation() = Eigen::Vector3d(r[1].get<double>(), r[2].get<double>(), r[3].get<double>());
    rows.push_back(row);
  }
  return rows;
}
nlohmann::json transform_json(const Eigen::Isometry3d& t) {
  nlohmann::json a = nlohmann::json::array();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) a.push_back(t.matrix()(r, c));
  return a;
}
Eigen::Isometry3d transform_of(const nlohmann::json& a) {
  if (!a.is_array() || a.size() != 16) throw std::invalid_argument("a transform must be 16 numbers (row-major 4x4)");
  Eigen::Isometry3d t;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) t.matrix()(r, c) = a[static_cast<std::size_t>(4 * r + c)].get<double>();
  return t;
}

struct SavedRun {
  std::string program, world, world_name, plan;
  std::uint64_t seed = 1;
  bool noise = true;
  robot::sim::Pose2 start;
  robot::sim::DriveState drive;
  motion::PoseEstimate odometry;
  std::uint64_t cycles = 0;    // every cycle of the run, over all its sessions
  std::uint64_t last_seq = 0;  // the last cycle run.json includes (0: none yet)
  std::string finish;
  std::string why;
  // Version 2 (issue 19): where the intention was, the trajectories so far
  // (odometry as odom_T_robot), the world frame in the simulator once adopted.
  std::optional<executor::IntentionState> intention;
  std::vector<Row> truth, estimated;
  std::optional<Eigen::Isometry3d> sim_T_world;
  std::vector<std::string> plans_done;
  std::string robot_id, join;  // --robot-id (the program's robot when not given) and --join
  std::string segmenter;       // --segmenter (empty in older files: the default)
};

nlohmann::json to_json(const SavedRun& r) {
  nlohmann::json cov = nlohmann::json::array();
  for (int i = 0; i < 9; ++i) cov.push_back(r.odometry.covariance(i / 3, i % 3));
  nlohmann::json j{{"format", kRunFormat},
                   {"version", kRunVersion},
                   {"program", r.program},
                   {"plan", r.plan},
                   {"world", r.world},
                   {"world_name", r.world_name},
                   {"seed", r.seed},
                   {"noise", r.noise},
                   {"start", pose_json(r.start)},
                   {"drive", {{"pose", pose_json(r.drive.pose)}, {"time_s", r.drive.time_s}, {"draws", r.drive.draws}}},
                   {"odometry", {{"pose", pose_json({r.odometry.x_m, r.odometry.y_m, r.odometry.yaw_rad})}, {"covariance", cov}}},
                   {"cycles", r.cycles},
                   {"last_seq", r.last_seq},
                   {"finish", r.finish},
                   {"why", r.why},
                   {"plans_done", r.plans_done},
                   {"robot_id", r.robot_id},
                   {"join", r.join},
                   {"segmenter", r.segmenter}};
  j["intention"] = r.intention ? executor::to_json(*r.intention) : nlohmann::json();
  j["trajectory_true"] = rows_json(r.truth);
  j["trajectory_odometry"] = rows_json(r.estimated);
  j["sim_T_world"] = r.sim_T_world ? transform_json(*r.sim_T_world) : nlohmann::json();
  return j;
}

Expected<SavedRun> load_saved_run(const std::string& path) {
  std::ifstream in(path);
  if (!in) return Error{ErrorCode::Io, fmt::format("{}: cannot read (is this a `wpca run --out` folder?)", path)};
  try {
    const auto j = nlohmann::json::parse(in);
    const int version = j.value("version", 0);
    if (j.value("format", "") != kRunFormat || version < 1 || version > kRunVersion)
      return Error{ErrorCode::Parse, fmt::format("{}: not a {} file of version 1..{}", path, kRunFormat, kRunVersion)};
    SavedRun r;
    r.program = j.at("program").get<std::string>();
    r.plan = j.at("plan").get<std::string>();
    r.world = j.at("world").get<std::string>();
    r.world_name = j.at("world_name").get<std::string>();
    r.seed = j.at("seed").get<std::uint64_t>();
    r.noise = j.at("noise").get<bool>();
    r.start = pose_of(j.at("start"));
    r.drive.pose = pose_of(j.at("drive").at("pose"));
    r.drive.time_s = j.at("drive").at("time_s").get<double>();
    r.drive.draws = j.at("drive").at("draws").get<std::uint64_t>();
    const auto o = pose_of(j.at("odometry").at("pose"));
    r.odometry.x_m = o.x_m;
    r.odometry.y_m = o.y_m;
    r.odometry.yaw_rad = o.yaw_rad;
    const auto& cov = j.at("odometry").at("covariance");
    if (cov.size() != 9) return Error{ErrorCode::Parse, fmt::format("{}: odometry.covariance must have 9 numbers", path)};
    for (int i = 0; i < 9; ++i) r.odometry.covariance(i / 3, i % 3) = cov.at(static_cast<std::size_t>(i)).get<double>();
    r.cycles = j.at("cycles").get<std::uint64_t>();
    r.finish = j.value("finish", "");
    if (version >= 2) {
      r.last_seq = j.at("last_seq").get<std::uint64_t>();
      r.why = j.value("why", "");
      r.plans_done = j.value("plans_done", std::vector<std::string>{});
      r.robot_id = j.value("robot_id", "");
      r.join = j.value("join", "");
      r.segmenter = j.value("segmenter", "");
      if (const auto& i = j.at("intention"); !i.is_null()) {
        auto s = executor::intention_from_json(i);
        if (!s) return Error{s.error().code, fmt::format("{}: {}", path, s.error().message)};
        r.intention = std::move(*s);
      }
      r.truth = rows_of(j.at("trajectory_true"));
      r.estimated = rows_of(j.at("trajectory_odometry"));
      if (const auto& t = j.at("sim_T_world"); !t.is_null()) r.sim_T_world = transform_of(t);
    }
    return r;
  } catch (const std::exception& e) {
    return Error{ErrorCode::Parse, fmt::format("{}: {}", path, e.what())};
  }
}

// Written whole or not at all (a run killed mid-write keeps the last run.json).
bool write_atomically(const fs::path& path, const std::string& text) {
  const fs::path partial = path.string() + ".partial";
  if (!write_text(partial, text)) return false;
  std::error_code ec;
  fs::rename(partial, path, ec);
  return !ec;
}

// --- the output folder: never destroyed (issue 19 §3) ----------------------------------

// Every file a run writes into --out (beliefs.db with SQLite's companions).
const std::vector<std::string>& run_files() {
  static const std::vector<std::string> files{"run.json",    "run.json.partial",    "beliefs.db",          "beliefs.db-wal",           "beliefs.db-shm",
                                              "beliefs.db-journal", "beliefs.json", "trajectory_true.tum", "trajectory_estimated.tum", "birdseye.png",
                                              "localization.json"};
  return files;
}
bool holds_run(const fs::path& dir) {
  std::error_code ec;
  return fs::exists(dir / "run.json", ec) || fs::exists(dir / "beliefs.db", ec);
}

// A new run's --out until its first cycle: should the run not start (a
// service, DDS Security or the store refuses, Ctrl-C first), the folder is
// left as it was: what the run created is removed, a folder it created too,
// and with --overwrite the old run's files (moved aside to
// .wpca-overwritten/) come back. commit() once the run starts: then the old
// run's files are gone for good.
class OutputFolder {
 public:
  OutputFolder() = default;
  OutputFolder(const OutputFolder&) = delete;
  OutputFolder& operator=(const OutputFolder&) = delete;
  ~OutputFolder() {
    if (!committed_) roll_back();
  }

  Expected<std::monostate> open(const fs::path& dir, bool overwrite) {
    dir_ = dir;
    std::error_code ec;
    if (fs::exists(dir, ec) && !fs::is_directory(dir, ec)) return Error{ErrorCode::Invalid, fmt::format("--out {} is a file, not a folder", dir.string())};
    if (!fs::exists(dir, ec)) {
      fs::create_directories(dir, ec);
      if (ec) return Error{ErrorCode::Io, fmt::format("cannot create the output folder {}: {}", dir.string(), ec.message())};
      created_dir_ = true;
    }
    for (const auto& f : run_files())
      if (fs::exists(dir / f, ec)) existed_.push_back(f);
    if (overwrite && !existed_.empty()) {
      backup_ = dir / ".wpca-overwritten";
      if (fs::exists(backup_, ec))
        return Error{ErrorCode::Invalid, fmt::format("{} is there from an --overwrite that did not finish: look into it, then remove it", backup_.string())};
      fs::create_directory(backup_, ec);
      if (ec) return Error{ErrorCode::Io, fmt::format("cannot create {}: {}", backup_.string(), ec.message())};
      for (const auto& f : existed_) {
        fs::rename(dir / f, backup_ / f, ec);
        if (ec) return Error{ErrorCode::Io, fmt::format("--overwrite: cannot move {} aside: {}", (dir / f).string(), ec.message())};
        moved_.push_back(f);
      }
      existed_.clear();
    }
    return std::monostate{};
  }

  void commit() {
    committed_ = true;
    std::error_code ec;
    if (!backup_.empty()) fs::remove_all(backup_, ec);
  }

 private:
  void roll_back() {
    if (dir_.empty()) return;
    std::error_code ec;
    for (const auto& f : run_files())
      if (std::find(existed_.begin(), existed_.end(), f) == existed_.end()) fs::remove(dir_ / f, ec);
    for (const auto& f : moved_) fs::rename(backup_ / f, dir_ / f, ec);
    if (!backup_.empty()) fs::remove(backup_, ec);  // only if empty
    if (created_dir_) fs::remove(dir_, ec);         // only if empty
  }

  fs::path dir_, backup_;
  bool created_dir_ = false, committed_ = false;
  std::vector<std::string> existed_, moved_;
};

// The adopted world frames of two robots at one corner differ by both
// corners' errors: 2-5 mm and < 2 deg in the Find World Frame tests
// (tests/executor/brain_e2e_tests.cpp); adopted beliefs carry this much more.
constexpr double kJoinSigmaM = 0.02;
constexpr double kJoinSigmaRad = 2.0 * M_PI / 180.0;

// --- wpca run --------------------------------------------------------------------

int fail(const std::string& what, int status = kExitError) {
  std::cerr << "wpca run: " << what << "\n";
  return status;
}

// "world frame found: origin at ... in the simulator; the true room corner ... is ... away".
std::string world_frame_line(const robot::sim::World& world, const Eigen::Isometry3d& sim_T_world) {
  const Eigen::Vector3d o3 = sim_T_world.translation();
  const auto corners = world.room_corners();
  std::string truth_note;
  if (!corners.empty()) {
    const auto* nearest = &corners.front();
    for (const auto& k : corners)
      if ((k.position - o3).norm() < (nearest->position - o3).norm()) nearest = &k;
    const double angle = std::acos(std::clamp(sim_T_world.linear().col(0).dot(nearest->x_axis), -1.0, 1.0)) * 180 / M_PI;
    truth_note = fmt::format("; the true room corner ({:.2f}, {:.2f}) is {:.1f} mm and {:.2f} deg away", nearest->position.x(), nearest->position.y(),
                             (nearest->position - o3).norm() * 1000, angle);
  }
  return fmt::format("world frame found: origin at ({:.3f}, {:.3f}, {:.3f}) m in the simulator{}", o3.x(), o3.y(), o3.z(), truth_note);
}

// --- localization.json: the benchmark's record (issue 23 §3, thesis §5.1-5.2) ------

// A stop of Sprunk's protocol as the thesis ran it (§5.1.3: "each time the
// robot stops"): State 8 of map_floor, "s8: take_data", the robot standing
// at the way-point its action set led to (Eqs. 5.2-5.5), and its twin after
// the lap, "g8: take_data" (the views of floor the lap missed). The rule:
// the cycle's plan is map_floor, its state s8 or g8, its command take_data,
// and it is not the reactive behaviour.
bool is_stop(const executor::CycleReport& r) {
  return !r.reactive && r.plan == "map_floor" && (r.state == "s8" || r.state == "g8") && r.command.kind == executor::Command::Kind::TakeData;
}

// The localization of one cycle once the world frame is known: the pose
// belief (world_T_robot) with its covariance (x, y, yaw).
struct LocalizedCycle {
  std::string plan, state, action;
  bool stop = false, lost = false;
  std::size_t landmarks = 0;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  std::optional<Eigen::Matrix3d> covariance;
};

nlohmann::json tum_row(const Eigen::Isometry3d& p) {
  Eigen::Quaterniond q(p.linear());
  q.normalize();
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  const Eigen::Vector3d t = p.translation();
  return {t.x(), t.y(), t.z(), q.x(), q.y(), q.z(), q.w()};
}

// "find_floor_plane, find_world_frame x2, shutdown": each plan once, in the
// order it first finished, with how often it ran (issue 21 §5).
std::string plans_done_line(const std::vector<std::string>& done) {
  std::vector<std::pair<std::string, int>> counted;
  for (const auto& p : done) {
    auto it = std::find_if(counted.begin(), counted.end(), [&](const auto& c) { return c.first == p; });
    if (it == counted.end()) counted.emplace_back(p, 1);
    else ++it->second;
  }
  std::string out;
  for (const auto& [plan, n] : counted) out += fmt::format("{}{}{}", out.empty() ? "" : ", ", plan, n > 1 ? fmt::format(" x{}", n) : "");
  return out;
}

// `--resume DIR` of a run that finished: say so, report it, run nothing.
int report_finished(const fs::path& dir, const SavedRun& s) {
  std::cout << fmt::format("wpca run: {} holds a finished run ({} after {} cycles{}): nothing to resume; start a new run with another --out or "
                           "--overwrite\n",
                           dir.string(), s.finish, s.cycles, s.why.empty() ? "" : ": " + s.why);
  if (!s.plans_done.empty()) std::cout << fmt::format("plans done: {}\n", plans_done_line(s.plans_done));
  // The world frame: where the run placed it in the simulator, else what beliefs.db says.
  std::optional<beliefs::BeliefId> in_db;
  if (auto db = beliefs::BeliefDb::open_existing((dir / "beliefs.db").string()))
    if (auto l = db->load())
      for (const auto& b : l->beliefs)
        if (b.type == beliefs::BeliefType::WorldFrame) in_db = b.id;
  auto world = robot::sim::World::load(s.world, s.world_name);
  if (s.sim_T_world && world) std::cout << world_frame_line(*world, *s.sim_T_world) << "\n";
  else if (in_db) std::cout << fmt::format("world frame found: belief {} in {} (its place in the simulator was not saved)\n", *in_db, (dir / "beliefs.db").string());
  else std::cout << "world frame: not found\n";
  return kExitFinished;
}

int run_embedded(RunOptions o, const CLI::App& cmd) {
  std::optional<SavedRun> saved;
  if (!o.resume.empty()) {
    // The saved run's world, start, seed and folder are the run's: another one would not be a resumption.
    for (const char* option : {"--start", "--seed", "--world", "--world-name", "--no-noise"})
      if (cmd.count(option) > 0) return fail(fmt::format("{} with --resume: a resumed run keeps the saved run's (drop {})", option, option));
    auto s = load_saved_run((fs::path(o.resume) / "run.json").string());
    if (!s) return fail(s.error().message);
    if (finished(s->finish)) return report_finished(o.resume, *s);
    if (!fs::exists(fs::path(o.resume) / "beliefs.db")) return fail(fmt::format("{}: no beliefs.db to resume from", o.resume));
    if (!o.plan.empty() && o.plan != s->plan)
      return fail(fmt::format("--plan {} with --resume: the saved run {}; drop --plan", o.plan, s->plan.empty() ? "let the goals choose" : "ran --plan " + s->plan));
    if (!s->intention) std::cerr << "wpca run: run.json of an older wpca (no intention saved): the plan restarts at its start state\n";
    if (s->finish != "stopped" && s->finish != "cycle limit reached" && s->finish != "running")
      std::cerr << fmt::format("wpca run: the saved run ended with '{}'; resuming anyway\n", s->finish);
    saved = *s;
    if (!o.robot_id.empty() && !s->robot_id.empty() && o.robot_id != s->robot_id)
      return fail(fmt::format("--robot-id {} with --resume: the saved run is robot '{}'; drop --robot-id", o.robot_id, s->robot_id));
    if (!s->robot_id.empty()) o.robot_id = s->robot_id;
    if (o.join.empty()) o.join = s->join;
    if (!o.join.empty())
      std::cerr << fmt::format("wpca run: resuming a --join {} run: the world-frame matcher starts afresh (the scores of corners seen before are not saved)\n",
                               o.join);
    if (o.program.empty()) o.program = s->program;
    if (cmd.count("--segmenter") > 0 && !s->segmenter.empty() && o.segmenter != s->segmenter)
      return fail(fmt::format("--segmenter {} with --resume: the saved run used {}; drop --segmenter", o.segmenter, s->segmenter));
    if (!s->segmenter.empty()) o.segmenter = s->segmenter;
    o.sim.world = s->world;
    o.sim.world_name = s->world_name;
    o.sim.seed = s->seed;
    o.sim.no_noise = !s->noise;
    o.plan = s->plan;
    o.out = o.resume;
  } else if (holds_run(o.out) && !o.overwrite) {
    return fail(fmt::format("--out {} holds a run already (run.json or beliefs.db): continue it with --resume {}, replace it with --overwrite, or give "
                            "another --out; nothing was changed",
                            o.out, o.out));
  }
  if (o.program.empty()) return fail("give the program to run (FILE.wp), or --resume DIR");
  if (auto d = check_domain(o.domain); !d) return fail(d.error().message);

  // Every check before anything is created or changed: the program compiles,
  // the executor takes it (--plan exists, the skills bind, a saved intention
  // fits), the world loads, the start pose is free.
  auto loaded = executor::load_program(o.program);
  if (!loaded) {
    std::cerr << loaded.error().message << (loaded.error().message.ends_with("\n") ? "" : "\n");
    return fail(fmt::format("{} does not compile; nothing was run", o.program));
  }
  const std::string robot_id = o.robot_id.empty() ? robot_name(loaded->program) : o.robot_id;
  if (robot_id.empty()) return fail(fmt::format("{} declares no robot (import one, e.g. robots/symmbot.wp)", o.program));
  executor::ExecutorOptions xo;
  xo.plan = o.plan;
  xo.max_cycles = o.max_cycles;
  for (const auto& text : o.virtual_walls) {
    auto wall = parse_virtual_wall(text);
    if (!wall) return fail(wall.error().message, 2);  // command-line usage, as CLI11's
    xo.skills.virtual_walls.push_back(*wall);
  }
  const executor::IntentionState* intention = saved && saved->intention ? &*saved->intention : nullptr;
  if (auto checked = executor::Executor::check(loaded->plans, xo, intention); !checked) return fail(checked.error().message + "; nothing was run");

  auto world = robot::sim::World::load(o.sim.world, o.sim.world_name);
  if (!world) return fail(world.error().message);
  robot::sim::Pose2 start;
  if (saved) {
    start = saved->start;
  } else if (!o.sim.start.empty()) {
    auto p = parse_start(o.sim.start);
    if (!p) return fail(p.error().message);
    start = *p;
  } else {
    const auto poses = sensor::random_poses(*world, 1, o.sim.seed);
    if (poses.empty()) return fail(fmt::format("world '{}' has no free pose to start from", world->name()));
    start = poses.front();
  }
  if (auto free = robot::sim::check_start(*world, saved ? saved->drive.pose : start, robot_radius_m()); !free)
    return fail((o.sim.start.empty() || saved ? "" : "--start: ") + free.error().message);

  auto store = beliefs::BeliefStore::from_program(robot_id, loaded->program, [] {
    beliefs::RevisionConfig c;
    c.adopt_world_frame_on_sight = false;  // state 14 adopts it (§3.6.7)
    return c;
  }());
  if (!store) return fail(store.error().message);
  const Eigen::Isometry3d mount = store->find("camera_pose") ? beliefs::pose(*store->find("camera_pose")) : robot::kinect_mount();

  std::cerr << fmt::format("wpca run: {} on the simulated {} in world '{}' from ({:.2f}, {:.2f}, {:.0f} deg), seed {}, DDS domain {}{}\n", o.program,
                           robot_id, world->name(), start.x_m, start.y_m, start.yaw_rad * 180 / M_PI, o.sim.seed, o.domain,
                           saved ? fmt::format(", resuming {} after cycle {}", o.resume, saved->last_seq) : "");
  const nodes::NodeOptions node{o.domain, robot_id};
  nodes::SimRobotSpec spec;
  spec.world_path = o.sim.world;
  spec.world_name = o.sim.world_name;
  spec.robot_T_camera = mount;
  spec.start = start;
  spec.seed = o.sim.seed;
  spec.noise = !o.sim.no_noise;
  if (saved) {
    spec.drive = saved->drive;
    spec.odometry = saved->odometry;
  }
  // make_robot starts the services that need no folder first: a DDS or DDS
  // Security refusal (this robot's partition not permitted, say) stops the
  // run there. Then the folder (a new run's is rolled back until the first
  // cycle: it outlives the robot) and the store.
  nodes::ExecutorNodeOptions eo;
  eo.ack_timeout = std::chrono::milliseconds(static_cast<long>(o.ack_timeout_s * 1000));
  eo.liveness_timeout = std::chrono::milliseconds(static_cast<long>(o.liveness_s * 1000));
  eo.start_truth = (saved ? saved->drive.pose : start).isometry();
  OutputFolder folder;
  const fs::path out(o.out);
  bool store_refused = false;
  robot::RobotConfig config;
  config.node = node;
  config.perception = perception_config(o.segmenter);
  config.sim_sensor = spec;
  config.motion = spec;
  config.executor = eo;
  config.open_store = [&]() -> Expected<robot::StoreParts> {
    store_refused = true;
    if (!saved)
      if (auto opened = folder.open(o.out, o.overwrite); !opened) return opened.error();
    auto db = beliefs::BeliefDb::open((out / "beliefs.db").string(), robot_id);
    if (!db) return db.error();
    store_refused = false;
    return robot::StoreParts{std::make_unique<beliefs::BeliefStore>(std::move(*store)), std::make_unique<beliefs::BeliefDb>(std::move(*db))};
  };
  // The fleet (issue 10): this robot's heartbeat, its peers, its belief set served to them.
  config.fleet = true;
  config.on_fleet_event = [](const nodes::FleetEvent& e) {
    std::cerr << fmt::format("wpca run: fleet: {} {}{}\n", e.robot, nodes::fleet_event_name(e.kind), e.detail.empty() ? "" : " (" + e.detail + ")");
  };
  auto services = robot::make_robot(std::move(config));
  if (!services) return fail(store_refused ? services.error().message : services.error().message + "; nothing was run");
  nodes::ExecutorNode* const executor_node = (*services)->executor();
  nodes::MotionNode* const motion_node = (*services)->motion();
  nodes::BeliefsNode* const beliefs_node = (*services)->beliefs();
  nodes::FleetNode* const fleet = (*services)->fleet();
  nodes::RobotState fleet_state;
  fleet_state.program = o.program;
  fleet->update(fleet_state);
  auto last = executor_node->wait_for_store();
  if (!last) return fail(last.error().message, kExitServiceGone);
  xo.first_seq = *last + 1;
  if (saved && saved->intention && *last != saved->last_seq)
    std::cerr << fmt::format("wpca run: beliefs.db holds cycle {} but run.json was saved after cycle {} (the run was killed mid-cycle): the beliefs may "
                             "be a cycle ahead of the plan\n",
                             *last, saved->last_seq);

  // Scenario 1 (thesis §5.5.1): the peer's belief set with its world-frame
  // image (belief 11); the corners this robot finds are scored against it.
  std::optional<nodes::ReceivedSet> joined;
  if (!o.join.empty()) {
    std::cerr << fmt::format("wpca run: joining '{}': waiting for it to know its world frame\n", o.join);
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
    bool ready = false;
    while (!ready && !stop_requested() && std::chrono::steady_clock::now() < deadline) {
      for (const auto& p : fleet->peers()) ready = ready || (p.robot == o.join && p.alive && p.state.world_frame_known);
      if (!ready) std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    if (stop_requested()) return fail(fmt::format("--join {}: interrupted while waiting; nothing was run", o.join), interrupted_status());
    if (!ready) return fail(fmt::format("--join {}: no live robot '{}' that knows its world frame on DDS domain {} within 120 s (wpca fleet lists the robots)",
                                        o.join, o.join, o.domain), kExitServiceGone);
    auto got = fleet->fetch(o.join);
    if (!got) return fail(fmt::format("--join {}: {}", o.join, got.error().message), kExitServiceGone);
    const beliefs::Belief* image = nullptr;
    for (const auto& b : got->beliefs)
      if (b.id == beliefs::kWorldFrameImageId && b.type == beliefs::BeliefType::Image2 && !b.image.empty()) image = &b;
    if (!image) return fail(fmt::format("--join {}: its belief set holds no world-frame image (belief 11 is empty)", o.join));
    auto corner = sharing::corner_image_from_belief(*image);
    if (!corner) return fail(fmt::format("--join {}: its world-frame image: {}", o.join, corner.error().message));
    xo.fleet_reference = executor::ExecutorOptions::FleetReference{*corner, {}, {}};
    std::cerr << fmt::format("wpca run: took {} beliefs of '{}' ({} chunk(s), {:.2f} s); its world-frame image is {}x{}: every corner found is scored "
                             "against it (Eq. 5.6)\n",
                             got->beliefs.size(), o.join, got->chunks, got->seconds, corner->width, corner->height);
    joined = std::move(*got);
  }
  // Ctrl-C and --max-cycles pause only where run.json and beliefs.db hold
  // everything: not while the store keeps a world-frame candidate in memory
  // (a resumed run would find no candidate to adopt); the run goes on to the
  // cycle that adopts or drops it.
  bool deferral_noted = false;
  xo.may_pause = [beliefs_node, &deferral_noted] {
    const bool may = !beliefs_node->world_frame_pending();
    if (!may && !deferral_noted) {
      std::cerr << "wpca run: pausing after the cycle that adopts or drops the world-frame candidate (the store keeps it in memory only)\n";
      deferral_noted = true;
    }
    return may;
  };
  auto brain = executor::Executor::create(loaded->plans, executor_node->ports(), xo);
  if (!brain) return fail(brain.error().message);
  if (intention)
    if (auto resumed = (*brain)->resume(*intention); !resumed) return fail(resumed.error().message);
  if (stop_requested() && !saved) return fail("interrupted before the first cycle; nothing was run", interrupted_status());
  folder.commit();  // the run starts: from here its folder is the new run's

  // What run.json keeps: the saved run's rows, then this session's (the
  // resumed start pose is the saved run's last row, not a cycle 0).
  SavedRun run;
  run.program = o.program;
  run.world = o.sim.world;
  run.world_name = o.sim.world_name;
  run.plan = o.plan;
  run.seed = o.sim.seed;
  run.noise = !o.sim.no_noise;
  run.start = start;
  run.robot_id = robot_id;
  run.join = o.join;
  run.segmenter = o.segmenter;
  run.cycles = saved ? saved->cycles : 0;
  run.last_seq = *last;
  if (saved) {
    run.truth = saved->truth;
    run.estimated = saved->estimated;
    run.sim_T_world = saved->sim_T_world;
  }
  const std::size_t earlier_truth = run.truth.size(), earlier_estimated = run.estimated.size();
  const std::uint64_t first_seq = xo.first_seq;
  auto session_rows = [&] {
    run.truth.resize(earlier_truth);
    run.estimated.resize(earlier_estimated);
    for (const auto& t : executor_node->truth())
      if (!saved || t.seq >= first_seq) run.truth.push_back({t.seq, t.pose});
    for (const auto& t : executor_node->odometry())
      if (!saved || t.seq >= first_seq) run.estimated.push_back({t.seq, t.pose});
  };
  auto save = [&](const std::string& finish) {
    run.drive = motion_node->drive_state();
    run.odometry = motion_node->odometry();
    run.finish = finish;
    run.why = (*brain)->why();
    run.intention = (*brain)->intention();
    run.plans_done = (*brain)->plans_done();
    session_rows();
    if (!write_atomically(out / "run.json", to_json(run).dump(1) + "\n")) std::cerr << fmt::format("wpca run: cannot write {}\n", (out / "run.json").string());
  };
  save("running");

  bool adopted = run.sim_T_world.has_value();
  std::optional<beliefs::AdoptReport> adoption;
  std::string adoption_error;
  const auto& view = executor_node->ports().beliefs();
  // The pose belief after each cycle once the world frame is known: the
  // localized estimate (§5.4), which world_T_odom at the end cannot give back.
  std::map<std::uint64_t, Eigen::Isometry3d> believed;
  std::string lap = "open";  // floor mapping's lap: open, closed or given up
  std::map<std::uint64_t, LocalizedCycle> localized;  // the same cycles with their covariance (localization.json)
  const auto finish = (*brain)->run(
      [&](const executor::CycleReport& r) {
        print_cycle(r, view);
        // Floor mapping's lap (map_floor.wp's near_start(): closed at the first next point, or given up round an island).
        for (const auto& e : r.events)
          if (e.starts_with("floor mapping: the lap is closed")) lap = "closed";
          else if (e.starts_with("floor mapping: the lap is given up")) lap = "given up";
        if (const auto* pose = view.find("robot_pose"); r.result.world_frame_known && pose && pose->type == beliefs::BeliefType::Pose) {
          believed[r.seq] = beliefs::pose(*pose);
          LocalizedCycle& l = localized[r.seq];
          l.plan = r.plan;
          l.state = r.state;
          l.action = r.action;
          l.stop = is_stop(r);
          l.lost = r.result.lost;
          l.landmarks = r.result.landmarks_matched;
          l.pose = believed[r.seq];
          if (pose->flat_sigma().size() == 9) l.covariance = pose->sigma<beliefs::PoseCovariance>().covariance;
        }
        executor_node->publish_status(r, false, "");
        fleet_state.goal = r.goal;
        fleet_state.plan = r.plan;
        fleet_state.state = r.state;
        fleet_state.last_cycle = r.seq;
        fleet_state.belief_count = r.result.belief_count;
        fleet_state.world_frame_known = r.result.world_frame_known;
        fleet_state.message = r.action;
        fleet->update(fleet_state);
        ++run.cycles;
        run.last_seq = r.seq;
        if (!adopted && r.command.kind == executor::Command::Kind::Store && r.command.store == beliefs::StoreCommand::AdoptWorldFrame &&
            r.result.world_frame_known) {
          Eigen::Isometry3d truth;
          for (const auto& [id, b] : view.all())
            if (b.type == beliefs::BeliefType::WorldFrame && executor_node->truth_at_last_frame(truth)) {
              run.sim_T_world = truth * beliefs::pose(b);
              adopted = true;
            }
          // Localized at the peer's corner: its world frame is ours; take its beliefs (§5.5.1).
          if (joined) {
            beliefs::Adoption how;
            how.source_robot = o.join;
            how.transform_sigma_m = kJoinSigmaM;
            how.transform_sigma_rad = kJoinSigmaRad;
            auto a = beliefs_node->adopt(joined->beliefs, how);
            if (a) {
              adoption = *a;
              std::cout << fmt::format("           adopted the belief set of '{}': {} received, {} added, {} merged, {} skipped\n", o.join, a->received,
                                       a->added, a->merged, a->skipped.size());
            } else {
              adoption_error = a.error().message;
              std::cout << fmt::format("           could not adopt the belief set of '{}': {}\n", o.join, adoption_error);
            }
          }
        }
        save("running");
      },
      [] { return stop_requested(); });
  const std::string finish_text = executor::finish_name(finish);
  save(finish_text);
  executor::CycleReport last_report;
  last_report.seq = (*brain)->next_seq() - 1;
  executor_node->publish_status(last_report, true, (*brain)->why());
  fleet_state.done = true;
  fleet_state.message = fmt::format("{}: {}", finish_text, (*brain)->why());
  fleet->update(fleet_state);
  if (o.serve_for_s > 0 && !stop_requested()) {
    std::cerr << fmt::format("wpca run: serving the beliefs to the fleet for {:.0f} s (Ctrl-C ends it)\n", o.serve_for_s);
    const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(static_cast<long long>(o.serve_for_s * 1000));
    while (!stop_requested() && std::chrono::steady_clock::now() < until) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }

  // What the run leaves behind.
  const auto state = beliefs_node->state();
  const auto snapshot = beliefs_node->snapshot();
  const mapping::FloorMap floor_map = beliefs_node->floor_map();
  (*services)->stop();
  std::vector<report::Stamped> truth, estimated;
  for (const auto& t : run.truth) truth.push_back({static_cast<double>(t.seq), t.pose});
  for (const auto& t : run.estimated) {
    // In the beliefs' frame: the localized pose of that cycle; else (before the
    // world frame, or cycles of an earlier session) the odometry placed by
    // the final world_T_odom (BeliefStore: StoreState::world_T_odom).
    const auto b = believed.find(t.seq);
    estimated.push_back({static_cast<double>(t.seq), b != believed.end() ? b->second : Eigen::Isometry3d(state.world_T_odom * t.pose)});
  }

  // 0 only when the program finished (interrupted: 130, cycle limit: 4, a service gone: 5, ...).
  int status = exit_status(finish, (*brain)->failed_in_ports());
  if (joined) {
    const auto* matcher = (*brain)->matcher();
    std::cout << fmt::format("\nworld-frame match against '{}': {}\n", o.join, (*brain)->match_decision().describe());
    if (matcher)
      for (std::size_t i = 0; i < matcher->corners().size(); ++i) {
        const auto& c = matcher->corners()[i];
        std::cout << fmt::format("  corner {} at ({:.2f}, {:.2f}) m in the odometry frame: best score {:.3f} over {} view(s)\n", i, c.position_in_odom_m.x(),
                                 c.position_in_odom_m.y(), c.best_score, c.sightings);
      }
    if (!adoption) {
      std::cout << fmt::format("nothing adopted from '{}'{}\n", o.join, adoption_error.empty() ? "" : ": " + adoption_error);
      if (status == kExitFinished) status = kExitError;
    }
  }
  const std::uint64_t session_cycles = (*brain)->cycles();
  std::cout << fmt::format("\nwpca run: {} after {} cycles{}: {}\n", finish_text, session_cycles,
                           saved ? fmt::format(" (resumed after cycle {}; {} in all)", saved->last_seq, run.cycles) : "", (*brain)->why());
  if (!(*brain)->plans_done().empty()) std::cout << fmt::format("plans done: {}\n", plans_done_line((*brain)->plans_done()));
  if (state.world_frame_known && adopted && run.sim_T_world) std::cout << world_frame_line(*world, *run.sim_T_world) << "\n";
  else if (state.world_frame_known) std::cout << "world frame found (its place in the simulator is unknown: no frame's truth was recorded)\n";
  else std::cout << "world frame: not found\n";
  const auto output_failed = [&status] {
    if (status == kExitFinished) status = kExitError;
  };
  // beliefs.json from the database: what is on disk.
  {
    auto db2 = beliefs::BeliefDb::open((out / "beliefs.db").string(), robot_id);
    auto l = db2 ? db2->load() : Expected<beliefs::Loaded>(db2.error());
    std::ofstream json(out / "beliefs.json");
    if (!l || !json || !beliefs::BeliefDb::export_json(*l, json, {2})) {
      std::cerr << fmt::format("wpca run: cannot write {}\n", (out / "beliefs.json").string());
      output_failed();
    }
  }
  if (!write_text(out / "trajectory_true.tum",
                  report::tum_trajectory(truth, "true world_T_robot in the simulator's frame, by cycle (the time column is the cycle)")) ||
      !write_text(out / "trajectory_estimated.tum",
                  report::tum_trajectory(estimated, state.world_frame_known ? "estimated world_T_robot (odometry placed in the adopted world frame), by cycle"
                                                                            : "odometry in the odometry frame, corrected by the walls seen again (no world frame found), by cycle"))) {
    std::cerr << fmt::format("wpca run: cannot write the trajectories to {}\n", out.string());
    output_failed();
  }
  report::BirdsEye picture;
  picture.world = &*world;
  picture.world_frame_known = state.world_frame_known && adopted && run.sim_T_world;
  picture.sim_T_world = picture.world_frame_known ? *run.sim_T_world : start.isometry();
  picture.beliefs = snapshot;
  picture.estimated = estimated;
  picture.truth = truth;
  // 2-sigma ellipses of the pose belief at the stops (issue 23 §4), ten
  // times their size: a localized robot's are a few centimetres across.
  picture.ellipse_scale = 10;
  for (const auto& [seq, l] : localized)
    if (l.stop && l.covariance) picture.covariances.push_back({l.pose.translation().head<2>(), l.covariance->topLeftCorner<2, 2>()});
  picture.title = fmt::format("wpca run {} - {} cycles, {}", fs::path(o.program).filename().string(), run.cycles, finish_text);
  if (auto png = report::draw_birds_eye(picture, (out / "birdseye.png").string()); !png) {
    std::cerr << "wpca run: " << png.error().message << "\n";
    output_failed();
  }
  std::string map_files;
  std::optional<double> coverage_pct;
  // The floor map (thesis §5.3): a picture, ROS map_server's PGM + YAML, and
  // in the simulator how much of the floor there is to map it holds.
  if (floor_map.count(mapping::Occupancy::Free) > 0) {
    mapping::PngOverlay overlay;
    for (const auto& e : estimated) overlay.path_xy.push_back(e.pose.translation().head<2>());
    auto png = floor_map.write_png((out / "floor_map.png").string(), overlay);
    auto ros = floor_map.write_ros_map((out / "floor_map").string());
    if (!png || !ros) {
      std::cerr << "wpca run: " << (!png ? png.error().message : ros.error().message) << "\n";
      output_failed();
    } else {
      map_files = ", floor_map.png, floor_map.pgm, floor_map.yaml";
    }
    std::string covered;
    if (picture.world_frame_known) {
      // The reachable floor is the simulator's; virtual walls are given in the world frame.
      const Eigen::Isometry3d& sim_T_world = *run.sim_T_world;
      std::vector<robot::sim::VirtualWall> walls;
      for (const auto& w : xo.skills.virtual_walls)
        walls.emplace_back((sim_T_world * Eigen::Vector3d(w[0], w[1], 0)).head<2>(), (sim_T_world * Eigen::Vector3d(w[2], w[3], 0)).head<2>());
      const GridMask reachable = robot::sim::reachable_floor(*world, Eigen::Vector2d(start.x_m, start.y_m), robot::sim::MotionModel{}.robot_radius_m,
                                                            floor_map.cell_m(), walls);
      Eigen::Isometry2d sim_T_map = Eigen::Isometry2d::Identity();
      sim_T_map.linear() = Eigen::Rotation2Dd(std::atan2(sim_T_world.linear()(1, 0), sim_T_world.linear()(0, 0))).toRotationMatrix();
      sim_T_map.translation() = sim_T_world.translation().head<2>();
      coverage_pct = 100 * mapping::coverage(floor_map, reachable, sim_T_map);
      covered = fmt::format(", {:.1f} % of the reachable floor (the simulator's)", *coverage_pct);
    }
    std::cout << fmt::format("floor map: {:.1f} m2 free, boundary {:.1f} m{}\n", floor_map.free_area_m2(), floor_map.boundary_length_m(), covered);
  }
  // localization.json (issue 23 §3, the benchmark's record): every cycle of
  // this session once the world frame is known, the pose belief with its
  // covariance beside the truth in the true world frame (true_world_frame()),
  // the stops marked (is_stop()), and how the run went.
  if (picture.world_frame_known) {
    const report::TrueWorldFrame tf = report::true_world_frame(*world, *run.sim_T_world);
    std::map<std::uint64_t, Eigen::Isometry3d> truth_at;
    for (const auto& t : run.truth) truth_at[t.seq] = t.pose;
    nlohmann::json rows = nlohmann::json::array();
    // A resumed run: the earlier sessions' rows first (their localization.json).
    if (saved) {
      std::ifstream in(out / "localization.json");
      try {
        if (in) {
          const auto earlier = nlohmann::json::parse(in);  // named: a temporary's .at() would dangle in the loop
          for (const auto& row : earlier.at("rows"))
            if (row.at("cycle").get<std::uint64_t>() < first_seq) rows.push_back(row);
        }
      } catch (const std::exception& e) {
        std::cerr << fmt::format("wpca run: the earlier {}: {}; it holds this session's cycles only\n", (out / "localization.json").string(), e.what());
      }
    }
    for (const auto& [seq, l] : localized) {
      // The truth is kept at the cycles that move the robot; a take_data or
      // store cycle stands where the last of them left it.
      auto t = truth_at.upper_bound(seq);
      if (t == truth_at.begin()) continue;
      --t;
      nlohmann::json cov = nlohmann::json();
      if (l.covariance) {
        cov = nlohmann::json::array();
        for (int i = 0; i < 9; ++i) cov.push_back((*l.covariance)(i / 3, i % 3));
      }
      rows.push_back({{"cycle", seq},
                      {"plan", l.plan},
                      {"state", l.state},
                      {"action", l.action},
                      {"stop", l.stop},
                      {"lost", l.lost},
                      {"landmarks", l.landmarks},
                      {"estimated", tum_row(l.pose)},
                      {"covariance", cov},
                      {"true", tum_row(tf.sim_T_true.inverse() * t->second)}});
    }
    const auto& done = (*brain)->plans_done();
    nlohmann::json j{{"format", "wpca-localization"},
                     {"version", 1},
                     {"program", o.program},
                     {"world", o.sim.world},
                     {"world_name", world->name()},
                     {"seed", o.sim.seed},
                     {"segmenter", o.segmenter},
                     {"finish", finish_text},
                     {"cycles", run.cycles},
                     {"plans_done", done},
                     {"loop_closed", lap == "closed"},
                     {"lap", lap},
                     {"map_floor_done", std::find(done.begin(), done.end(), "map_floor") != done.end()},
                     {"coverage_pct", coverage_pct ? nlohmann::json(*coverage_pct) : nlohmann::json()},
                     {"floor_free_m2", floor_map.free_area_m2()},
                     {"floor_boundary_m", floor_map.boundary_length_m()},
                     {"stop_rule", "plan map_floor, state s8 (State 8 of thesis Figure 5.3) or g8 (its twin after the lap), command take_data, not reactive"},
                     {"pose_order", "x y z qx qy qz qw (TUM); estimated: the pose belief in the adopted world frame; true: the simulator's truth in "
                                    "the true world frame"},
                     {"covariance_order", "row-major 3x3 over x (m), y (m), yaw (rad)"},
                     {"sim_T_world", transform_json(*run.sim_T_world)},
                     {"sim_T_true_world", transform_json(tf.sim_T_true)},
                     {"true_world_frame", tf.source},
                     {"adopted_vs_true", {{"offset_m", tf.offset_m}, {"angle_deg", tf.angle_deg}}},
                     {"session_first_cycle", first_seq},
                     {"rows", rows}};
    if (!write_atomically(out / "localization.json", j.dump(1) + "\n")) {
      std::cerr << fmt::format("wpca run: cannot write {}\n", (out / "localization.json").string());
      output_failed();
    } else {
      map_files += ", localization.json";
    }
  }
  std::cout << fmt::format("wrote {}: beliefs.db, beliefs.json, trajectory_true.tum, trajectory_estimated.tum, birdseye.png{}, run.json\n", out.string(),
                           map_files);
  if (finish == executor::Finish::Stopped) std::cout << fmt::format("stopped; continue with: wpca run --resume {}\n", out.string());
  if (finish == executor::Finish::MaxCycles) std::cout << fmt::format("the cycle limit is reached; continue with: wpca run --resume {} [--max-cycles N]\n", out.string());
  return status;
}

class RunCommand final : public Command {
 public:
  std::string name() const override { return "run"; }
  std::string summary() const override {
    return "run a plan program on the simulated robot: every service in one process over DDS, one line per cycle; writes beliefs, "
           "trajectories and a bird's-eye PNG to --out";
  }
  void configure(CLI::App& cmd) override {
    cmd_ = &cmd;
    cmd.add_option("program", o_.program, "the program (.wp): robot, beliefs, goals and plans, e.g. examples/plans/find_world_frame.wp")
        ->check(CLI::ExistingFile);
    cmd.add_option("--plan", o_.plan, "run this plan once instead of letting the goals choose");
    cmd.add_option("--virtual-wall", o_.virtual_walls,
                   "floor mapping (thesis §5.3.9): a software wall the robot does not map past, x1,y1,x2,y2 in metres in the world frame "
                   "(repeat for more; e.g. a corridor's mouth)")
        ->allow_extra_args(false);
    add_sim(cmd, o_.sim);
    add_segmenter(cmd, o_.segmenter);
    auto* out = cmd.add_option("--out", o_.out,
                               "folder for beliefs.db, beliefs.json, trajectories, birdseye.png, run.json, localization.json (the pose belief and the truth per cycle, the stops marked: bench/README.md); one that holds a run already "
                               "(run.json or beliefs.db) is refused unless --resume or --overwrite")
                    ->capture_default_str();
    auto* resume = cmd.add_option("--resume", o_.resume,
                                  "continue a stopped run from its --out folder (its beliefs.db and run.json) exactly where it stopped: the "
                                  "same plan, state and pending actions; a finished run is reported, not run again")
                       ->check(CLI::ExistingDirectory)
                       ->excludes(out);
    cmd.add_flag("--overwrite", o_.overwrite, "replace the run in --out (its files are removed once the new run has started)")->excludes(resume);
    cmd.add_option("--max-cycles", o_.max_cycles, "stop after this many cycles (exit 4; --resume continues)")
        ->check(count_range(1, 1000000000))
        ->capture_default_str();
    cmd.add_option("--robot-id", o_.robot_id, "the robot's id on DDS (default: the robot the program declares)");
    cmd.add_option("--serve-for", o_.serve_for_s, "after the run, stay in the fleet and serve the beliefs to peers this many seconds (Ctrl-C ends it)")
        ->check(finite_range(0, 1e7));
    cmd.add_option("--join", o_.join,
                   "scenario 1 (thesis §5.5.1): take PEER's world-frame image, find that corner by image correlation (Eq. 5.6), "
                   "localize in PEER's world frame and adopt PEER's belief set instead of building one");
    add_domain(cmd, o_.domain);
    cmd.footer(kExitHelp);
  }
  bool handles_stop_signals() const override { return true; }
  int run(const AppOptions&) override { return run_embedded(o_, *cmd_); }

 private:
  RunOptions o_;
  const CLI::App* cmd_ = nullptr;
};

}  // namespace

std::unique_ptr<Command> make_run_command() { return std::make_unique<RunCommand>(); }

}  // namespace wpca::app
