#include "run.hpp"

#include <atomic>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <thread>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "report.hpp"
#include "wpca/beliefs/persistence.hpp"
#include "wpca/beliefs/store.hpp"
#include "wpca/core/paths.hpp"
#include "wpca/executor/executor.hpp"
#include "wpca/nodes/fleet.hpp"
#include "wpca/nodes/nodes.hpp"
#include "wpca/sharing/matching.hpp"
#include "wpca/sensor/source.hpp"

namespace wpca::app {

namespace {

namespace fs = std::filesystem;

std::atomic<bool> g_stop{false};
extern "C" void on_run_signal(int) { g_stop = true; }

constexpr const char* kRunFormat = "wpca-run";
constexpr int kRunVersion = 1;

struct RunOptions {
  std::string program;
  std::string plan;
  std::string world = find_beside_binaries("share/wpca/examples/worlds/lab.wp");
  std::string world_name;
  std::string start;  // x,y,yaw_deg; empty: a seeded random pose
  std::uint64_t seed = 1;
  std::string out = "wpca-run";
  std::string resume;
  std::uint64_t max_cycles = 400;
  int domain = [] {
    const char* env = std::getenv("WPCA_DOMAIN");
    return env && *env ? std::atoi(env) : 0;
  }();
  std::string robot_id;
  bool no_noise = false;
  bool wait_for_services = false;
  double ack_timeout_s = 5.0;
  double liveness_s = 3.0;
  std::string store;  // service executor: nothing; run: out/beliefs.db
  // Fleet sharing (issue 10): keep serving the beliefs this long after the
  // plan ends; join a peer's world frame (thesis §5.5.1).
  double serve_for_s = 0.0;
  std::string join;
};

RunOptions g_run;
CLI::App *g_run_cmd = nullptr, *g_executor_cmd = nullptr, *g_motion_cmd = nullptr;

void add_domain(CLI::App* cmd) {
  cmd->add_option("--domain", g_run.domain, "DDS domain id, 0..232 (default: $WPCA_DOMAIN, else 0)")->check(CLI::Range(0, 232))->capture_default_str();
}
void add_sim(CLI::App* cmd) {
  cmd->add_option("--world", g_run.world, "the simulated world (.wp)")->check(CLI::ExistingFile)->capture_default_str();
  cmd->add_option("--world-name", g_run.world_name, "which world of the file (default: the first)");
  cmd->add_option("--start", g_run.start, "start pose x,y,yaw_deg in the world (default: a random pose chosen by --seed)");
  cmd->add_option("--seed", g_run.seed, "seed of the simulator (start pose, motion and depth noise)")->capture_default_str();
  cmd->add_flag("--no-noise", g_run.no_noise, "ideal depth frames");
}

std::string robot_name(const lang::Program& program) {
  for (const auto& d : program.decls)
    if (std::holds_alternative<lang::RobotDecl>(d.body)) return d.name;
  return {};
}

// --- the saved run (resume) ------------------------------------------------------

nlohmann::json pose_json(const robot::sim::Pose2& p) { return {{"x_m", p.x_m}, {"y_m", p.y_m}, {"yaw_deg", p.yaw_rad * 180.0 / M_PI}}; }
robot::sim::Pose2 pose_of(const nlohmann::json& j) {
  return {j.at("x_m").get<double>(), j.at("y_m").get<double>(), j.at("yaw_deg").get<double>() * M_PI / 180.0};
}

struct SavedRun {
  std::string program, world, world_name, plan;
  std::uint64_t seed = 1;
  bool noise = true;
  robot::sim::Pose2 start;
  robot::sim::DriveState drive;
  motion::PoseEstimate odometry;
  std::uint64_t cycles = 0;
  std::string finish;
};

nlohmann::json to_json(const SavedRun& r) {
  nlohmann::json cov = nlohmann::json::array();
  for (int i = 0; i < 9; ++i) cov.push_back(r.odometry.covariance(i / 3, i % 3));
  return {{"format", kRunFormat},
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
          {"finish", r.finish}};
}

Expected<SavedRun> load_saved_run(const std::string& path) {
  std::ifstream in(path);
  if (!in) return Error{ErrorCode::Io, fmt::format("{}: cannot read (is this a `wpca run --out` folder?)", path)};
  try {
    const auto j = nlohmann::json::parse(in);
    if (j.value("format", "") != kRunFormat || j.value("version", 0) != kRunVersion)
      return Error{ErrorCode::Parse, fmt::format("{}: not a {} version {} file", path, kRunFormat, kRunVersion)};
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
    return r;
  } catch (const nlohmann::json::exception& e) {
    return Error{ErrorCode::Parse, fmt::format("{}: {}", path, e.what())};
  }
}

bool write_text(const fs::path& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
  return static_cast<bool>(out);
}

// --- progress ------------------------------------------------------------------

std::string counts(const executor::BeliefView& view) {
  return fmt::format("{} beliefs ({} planes, {} corners)", view.size(), view.count(beliefs::BeliefType::Plane),
                     view.count(beliefs::BeliefType::Corner));
}

void print_cycle(const executor::CycleReport& r, const executor::BeliefView& view) {
  const std::string where = r.reactive ? "reactive: bumped, backing off" : fmt::format("{} / {} / {}", r.goal.empty() ? "-" : r.goal, r.plan, r.state);
  std::string what = r.action;
  if (r.result.bumped) what += " (bumped)";
  if (r.result.percept) {
    const auto& p = *r.result.percept;
    what += fmt::format(": {} planes{}", p.planes.size(), p.world_frame ? ", corner in view" : "");
  }
  std::cout << fmt::format("cycle {:>3}  {:<44} {:<34} {}{}\n", r.seq, where, what, counts(view), r.result.world_frame_known ? ", world frame known" : "");
  if (!r.match.empty()) std::cout << fmt::format("           world-frame match: {}\n", r.match);
  std::cout << std::flush;
}

// The adopted world frames of two robots at one corner differ by both
// corners' errors: 2-5 mm and < 2 deg in the Find World Frame tests
// (tests/executor/brain_e2e_tests.cpp); adopted beliefs carry this much more.
constexpr double kJoinSigmaM = 0.02;
constexpr double kJoinSigmaRad = 2.0 * M_PI / 180.0;

// --- wpca run --------------------------------------------------------------------

int fail(const std::string& what) {
  std::cerr << "wpca run: " << what << "\n";
  return 1;
}

int run_embedded() {
  RunOptions o = g_run;
  std::optional<SavedRun> saved;
  if (!o.resume.empty()) {
    auto s = load_saved_run((fs::path(o.resume) / "run.json").string());
    if (!s) return fail(s.error().message);
    if (!fs::exists(fs::path(o.resume) / "beliefs.db")) return fail(fmt::format("{}: no beliefs.db to resume from", o.resume));
    if (s->finish != "stopped" && s->finish != "cycle limit reached" && !s->finish.empty())
      std::cerr << fmt::format("wpca run: the saved run ended with '{}'; resuming anyway\n", s->finish);
    saved = *s;
    if (o.program.empty()) o.program = s->program;
    o.world = s->world;
    o.world_name = s->world_name;
    o.seed = s->seed;
    o.no_noise = !s->noise;
    if (o.plan.empty()) o.plan = s->plan;
    o.out = o.resume;
  }
  if (o.program.empty()) return fail("give the program to run (FILE.wp), or --resume DIR");

  // Nothing runs before the whole program compiles.
  auto loaded = executor::load_program(o.program);
  if (!loaded) {
    std::cerr << loaded.error().message << (loaded.error().message.ends_with("\n") ? "" : "\n");
    return fail(fmt::format("{} does not compile; nothing was run", o.program));
  }
  const std::string robot_id = o.robot_id.empty() ? robot_name(loaded->program) : o.robot_id;
  if (robot_id.empty()) return fail(fmt::format("{} declares no robot (import one, e.g. robots/symmbot.wp)", o.program));

  auto world = robot::sim::World::load(o.world, o.world_name);
  if (!world) return fail(world.error().message);
  robot::sim::Pose2 start;
  if (saved) {
    start = saved->start;
  } else if (!o.start.empty()) {
    auto p = sensor::parse_pose(o.start);
    if (!p) return fail(fmt::format("--start '{}' must be x,y,yaw_deg (finite metres, degrees)", o.start));
    start = *p;
  } else {
    const auto poses = sensor::random_poses(*world, 1, o.seed);
    if (poses.empty()) return fail(fmt::format("world '{}' has no free pose to start from", world->name()));
    start = poses.front();
  }

  std::error_code ec;
  fs::create_directories(o.out, ec);
  if (ec) return fail(fmt::format("cannot create the output folder {}: {}", o.out, ec.message()));
  const fs::path out(o.out);

  auto store = beliefs::BeliefStore::from_program(robot_id, loaded->program, [] {
    beliefs::RevisionConfig c;
    c.adopt_world_frame_on_sight = false;  // state 14 adopts it (§3.6.7)
    return c;
  }());
  if (!store) return fail(store.error().message);
  const Eigen::Isometry3d mount = store->find("camera_pose") ? beliefs::pose(*store->find("camera_pose")) : robot::kinect_mount();
  if (!saved && fs::exists(out / "beliefs.db")) fs::remove(out / "beliefs.db");  // a new run starts from the innate beliefs
  auto db = beliefs::BeliefDb::open((out / "beliefs.db").string(), robot_id);
  if (!db) return fail(db.error().message);

  std::cerr << fmt::format("wpca run: {} on the simulated {} in world '{}' from ({:.2f}, {:.2f}, {:.0f} deg), seed {}, DDS domain {}{}\n", o.program,
                           robot_id, world->name(), start.x_m, start.y_m, start.yaw_rad * 180 / M_PI, o.seed, o.domain,
                           saved ? fmt::format(", resuming {}", o.resume) : "");
  const nodes::NodeOptions node{o.domain, robot_id};
  nodes::SimRobotSpec spec;
  spec.world_path = o.world;
  spec.world_name = o.world_name;
  spec.robot_T_camera = mount;
  spec.start = start;
  spec.seed = o.seed;
  spec.noise = !o.no_noise;
  if (saved) {
    spec.drive = saved->drive;
    spec.odometry = saved->odometry;
  }
  auto beliefs_node = nodes::BeliefsNode::start(node, std::make_unique<beliefs::BeliefStore>(std::move(*store)),
                                                std::make_unique<beliefs::BeliefDb>(std::move(*db)));
  if (!beliefs_node) return fail(beliefs_node.error().message);
  // The fleet (issue 10): this robot's heartbeat, its peers, its belief set served to them.
  auto fleet = nodes::FleetNode::start(
      node, {}, [&beliefs_node](const std::string& query) { return (*beliefs_node)->belief_set(query); },
      [](const nodes::FleetEvent& e) {
        std::cerr << fmt::format("wpca run: fleet: {} {}{}\n", e.robot, nodes::fleet_event_name(e.kind), e.detail.empty() ? "" : " (" + e.detail + ")");
      });
  if (!fleet) return fail(fleet.error().message);
  nodes::RobotState fleet_state;
  fleet_state.program = o.program;
  (*fleet)->update(fleet_state);
  auto perception_node = nodes::PerceptionNode::start(node);
  if (!perception_node) return fail(perception_node.error().message);
  auto sensor_node = nodes::SimSensorNode::start(node, spec);
  if (!sensor_node) return fail(sensor_node.error().message);
  auto motion_node = nodes::MotionNode::start(node, spec);
  if (!motion_node) return fail(motion_node.error().message);
  nodes::ExecutorNodeOptions eo;
  eo.ack_timeout = std::chrono::milliseconds(static_cast<long>(o.ack_timeout_s * 1000));
  eo.liveness_timeout = std::chrono::milliseconds(static_cast<long>(o.liveness_s * 1000));
  eo.start_truth = (saved ? saved->drive.pose : start).isometry();
  auto executor_node = nodes::ExecutorNode::start(node, eo);
  if (!executor_node) return fail(executor_node.error().message);
  auto last = (*executor_node)->wait_for_store();
  if (!last) return fail(last.error().message);

  executor::ExecutorOptions xo;
  xo.plan = o.plan;
  xo.max_cycles = o.max_cycles;
  xo.first_seq = *last + 1;

  // Scenario 1 (thesis §5.5.1): the peer's belief set with its world-frame
  // image (belief 11); the corners this robot finds are scored against it.
  std::optional<nodes::ReceivedSet> joined;
  if (!o.join.empty()) {
    std::cerr << fmt::format("wpca run: joining '{}': waiting for it to know its world frame\n", o.join);
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
    bool ready = false;
    while (!ready && !g_stop && std::chrono::steady_clock::now() < deadline) {
      for (const auto& p : (*fleet)->peers()) ready = ready || (p.robot == o.join && p.alive && p.state.world_frame_known);
      if (!ready) std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    if (!ready) return fail(fmt::format("--join {}: no live robot '{}' that knows its world frame on DDS domain {} within 120 s (wpca fleet lists the robots)",
                                        o.join, o.join, o.domain));
    auto got = (*fleet)->fetch(o.join);
    if (!got) return fail(fmt::format("--join {}: {}", o.join, got.error().message));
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
  auto brain = executor::Executor::create(loaded->plans, (*executor_node)->ports(), xo);
  if (!brain) return fail(brain.error().message);

  SavedRun run{o.program, o.world, o.world_name, o.plan, o.seed, !o.no_noise, start, {}, {}, saved ? saved->cycles : 0, ""};
  auto save = [&](const std::string& finish) {
    run.drive = (*motion_node)->drive_state();
    run.odometry = (*motion_node)->odometry();
    run.finish = finish;
    write_text(out / "run.json", to_json(run).dump(2) + "\n");
  };
  save("running");

  bool adopted = false;
  std::optional<beliefs::AdoptReport> adoption;
  std::string adoption_error;
  Eigen::Isometry3d sim_T_world = Eigen::Isometry3d::Identity();
  const auto& view = (*executor_node)->ports().beliefs();
  const auto finish = (*brain)->run(
      [&](const executor::CycleReport& r) {
        print_cycle(r, view);
        (*executor_node)->publish_status(r, false, "");
        fleet_state.goal = r.goal;
        fleet_state.plan = r.plan;
        fleet_state.state = r.state;
        fleet_state.last_cycle = r.seq;
        fleet_state.belief_count = r.result.belief_count;
        fleet_state.world_frame_known = r.result.world_frame_known;
        fleet_state.message = r.action;
        (*fleet)->update(fleet_state);
        ++run.cycles;
        if (!adopted && r.command.kind == executor::Command::Kind::Store && r.command.store == beliefs::StoreCommand::AdoptWorldFrame &&
            r.result.world_frame_known) {
          Eigen::Isometry3d truth;
          for (const auto& [id, b] : view.all())
            if (b.type == beliefs::BeliefType::WorldFrame && (*executor_node)->truth_at_last_frame(truth)) {
              sim_T_world = truth * beliefs::pose(b);
              adopted = true;
            }
          // Localized at the peer's corner: its world frame is ours; take its beliefs (§5.5.1).
          if (joined) {
            beliefs::Adoption how;
            how.source_robot = o.join;
            how.transform_sigma_m = kJoinSigmaM;
            how.transform_sigma_rad = kJoinSigmaRad;
            auto a = (*beliefs_node)->adopt(joined->beliefs, how);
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
      [] { return g_stop.load(); });
  const std::string finish_text = executor::finish_name(finish);
  save(finish_text);
  executor::CycleReport last_report;
  last_report.seq = (*brain)->next_seq() - 1;
  (*executor_node)->publish_status(last_report, true, (*brain)->why());
  fleet_state.done = true;
  fleet_state.message = fmt::format("{}: {}", finish_text, (*brain)->why());
  (*fleet)->update(fleet_state);
  if (o.serve_for_s > 0 && !g_stop) {
    std::cerr << fmt::format("wpca run: serving the beliefs to the fleet for {:.0f} s (Ctrl-C ends it)\n", o.serve_for_s);
    const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(static_cast<long long>(o.serve_for_s * 1000));
    while (!g_stop && std::chrono::steady_clock::now() < until) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }

  // What the run leaves behind.
  const auto state = (*beliefs_node)->state();
  const auto snapshot = (*beliefs_node)->snapshot();
  std::vector<report::Stamped> truth, estimated;
  for (const auto& t : (*executor_node)->truth()) truth.push_back({static_cast<double>(t.seq), t.pose});
  for (const auto& t : (*executor_node)->odometry())
    estimated.push_back({static_cast<double>(t.seq), state.world_frame_known ? Eigen::Isometry3d(state.world_T_odom * t.pose) : t.pose});
  fleet->reset();
  executor_node->reset();
  motion_node->reset();
  sensor_node->reset();
  perception_node->reset();
  beliefs_node->reset();

  int status = finish == executor::Finish::Terminated || finish == executor::Finish::PlanDone || finish == executor::Finish::Stopped ? 0 : 1;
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
      status = finish == executor::Finish::Ambiguous ? 3 : 1;
    }
  }
  std::cout << fmt::format("\nwpca run: {} after {} cycles: {}\n", finish_text, (*brain)->cycles(), (*brain)->why());
  if (!(*brain)->plans_done().empty()) {
    std::string plans;
    for (const auto& p : (*brain)->plans_done()) plans += (plans.empty() ? "" : ", ") + p;
    std::cout << fmt::format("plans done: {}\n", plans);
  }
  if (state.world_frame_known && adopted) {
    const Eigen::Vector3d o3 = sim_T_world.translation();
    const auto corners = world->room_corners();
    std::string truth_note;
    if (!corners.empty()) {
      const auto* nearest = &corners.front();
      for (const auto& k : corners)
        if ((k.position - o3).norm() < (nearest->position - o3).norm()) nearest = &k;
      const double angle = std::acos(std::clamp(sim_T_world.linear().col(0).dot(nearest->x_axis), -1.0, 1.0)) * 180 / M_PI;
      truth_note = fmt::format("; the true room corner ({:.2f}, {:.2f}) is {:.1f} mm and {:.2f} deg away", nearest->position.x(), nearest->position.y(),
                               (nearest->position - o3).norm() * 1000, angle);
    }
    std::cout << fmt::format("world frame found: origin at ({:.3f}, {:.3f}, {:.3f}) m in the simulator{}\n", o3.x(), o3.y(), o3.z(), truth_note);
  } else {
    std::cout << "world frame: not found\n";
  }
  // beliefs.json from the database: what is on disk.
  {
    auto db2 = beliefs::BeliefDb::open((out / "beliefs.db").string(), robot_id);
    auto l = db2 ? db2->load() : Expected<beliefs::Loaded>(db2.error());
    std::ofstream json(out / "beliefs.json");
    if (!l || !json || !beliefs::BeliefDb::export_json(*l, json, {2})) {
      std::cerr << fmt::format("wpca run: cannot write {}\n", (out / "beliefs.json").string());
      status = 1;
    }
  }
  write_text(out / "trajectory_true.tum", report::tum_trajectory(truth, "true world_T_robot in the simulator's frame, by cycle (the time column is the cycle)"));
  write_text(out / "trajectory_estimated.tum",
             report::tum_trajectory(estimated, state.world_frame_known ? "estimated world_T_robot (odometry placed in the adopted world frame), by cycle"
                                                                       : "odometry (odom_T_robot; no world frame found), by cycle"));
  report::BirdsEye picture;
  picture.world = &*world;
  picture.world_frame_known = state.world_frame_known && adopted;
  picture.sim_T_world = picture.world_frame_known ? sim_T_world : start.isometry();
  picture.beliefs = snapshot;
  picture.estimated = estimated;
  picture.truth = truth;
  picture.title = fmt::format("wpca run {} - {} cycles, {}", fs::path(o.program).filename().string(), (*brain)->cycles(), finish_text);
  if (auto png = report::draw_birds_eye(picture, (out / "birdseye.png").string()); !png) {
    std::cerr << "wpca run: " << png.error().message << "\n";
    status = 1;
  }
  std::cout << fmt::format("wrote {}: beliefs.db, beliefs.json, trajectory_true.tum, trajectory_estimated.tum, birdseye.png, run.json\n", out.string());
  if (finish == executor::Finish::Stopped) std::cout << fmt::format("stopped; continue with: wpca run --resume {}\n", out.string());
  return status;
}

// --- wpca service executor | motion ----------------------------------------------

int run_service_executor() {
  const RunOptions& o = g_run;
  auto loaded = executor::load_program(o.program);
  if (!loaded) {
    std::cerr << loaded.error().message << "\n";
    return std::cerr << fmt::format("wpca service executor: {} does not compile; nothing was run\n", o.program), 1;
  }
  const std::string robot_id = o.robot_id.empty() ? robot_name(loaded->program) : o.robot_id;
  if (robot_id.empty()) return std::cerr << "wpca service executor: the program declares no robot; give --robot-id\n", 1;
  nodes::ExecutorNodeOptions eo;
  eo.ack_timeout = std::chrono::milliseconds(static_cast<long>(o.ack_timeout_s * 1000));
  eo.liveness_timeout = std::chrono::milliseconds(static_cast<long>(o.liveness_s * 1000));
  eo.wait_for_lost_services = o.wait_for_services;
  auto node = nodes::ExecutorNode::start({o.domain, robot_id}, eo);
  if (!node) return std::cerr << "wpca service executor: " << node.error().message << "\n", 1;
  std::cerr << fmt::format("wpca service executor: {} for robot '{}' on DDS domain {}; waiting for its belief store\n", o.program, robot_id, o.domain);
  auto last = (*node)->wait_for_store();
  if (!last) return std::cerr << "wpca service executor: " << last.error().message << "\n", 1;
  executor::ExecutorOptions xo;
  xo.plan = o.plan;
  xo.max_cycles = o.max_cycles;
  xo.first_seq = *last + 1;
  auto brain = executor::Executor::create(loaded->plans, (*node)->ports(), xo);
  if (!brain) return std::cerr << "wpca service executor: " << brain.error().message << "\n", 1;
  const auto& view = (*node)->ports().beliefs();
  const auto finish = (*brain)->run(
      [&](const executor::CycleReport& r) {
        print_cycle(r, view);
        (*node)->publish_status(r, false, "");
      },
      [] { return g_stop.load(); });
  executor::CycleReport last_report;
  last_report.seq = (*brain)->next_seq() - 1;
  (*node)->publish_status(last_report, true, (*brain)->why());
  std::cout << fmt::format("wpca service executor: {} after {} cycles: {}\n", executor::finish_name(finish), (*brain)->cycles(), (*brain)->why());
  if (!o.out.empty() && g_executor_cmd->count("--out") > 0) {
    std::error_code ec;
    fs::create_directories(o.out, ec);
    std::vector<report::Stamped> truth, odometry;
    for (const auto& t : (*node)->truth()) truth.push_back({static_cast<double>(t.seq), t.pose});
    for (const auto& t : (*node)->odometry()) odometry.push_back({static_cast<double>(t.seq), t.pose});
    write_text(fs::path(o.out) / "trajectory_true.tum", report::tum_trajectory(truth, "true world_T_robot in the simulator's frame, by cycle"));
    write_text(fs::path(o.out) / "trajectory_odometry.tum", report::tum_trajectory(odometry, "odometry odom_T_robot, by cycle"));
  }
  return finish == executor::Finish::Terminated || finish == executor::Finish::PlanDone || finish == executor::Finish::Stopped ? 0 : 1;
}

int run_service_motion() {
  const RunOptions& o = g_run;
  auto world = robot::sim::World::load(o.world, o.world_name);
  if (!world) return std::cerr << "wpca service motion: " << world.error().message << "\n", 1;
  nodes::SimRobotSpec spec;
  spec.world_path = o.world;
  spec.world_name = o.world_name;
  spec.seed = o.seed;
  if (!o.start.empty()) {
    auto p = sensor::parse_pose(o.start);
    if (!p) return std::cerr << fmt::format("wpca service motion: --start '{}' must be x,y,yaw_deg\n", o.start), 1;
    spec.start = *p;
  } else {
    const auto poses = sensor::random_poses(*world, 1, o.seed);
    if (poses.empty()) return std::cerr << "wpca service motion: no free start pose\n", 1;
    spec.start = poses.front();
  }
  const std::string robot_id = o.robot_id.empty() ? "symmbot" : o.robot_id;
  auto node = nodes::MotionNode::start({o.domain, robot_id}, spec);
  if (!node) return std::cerr << "wpca service motion: " << node.error().message << "\n", 1;
  std::cerr << fmt::format("wpca service motion: simulated Create of '{}' in world '{}' from ({:.2f}, {:.2f}, {:.0f} deg), seed {}, DDS domain {}; Ctrl-C to stop\n",
                           robot_id, world->name(), spec.start.x_m, spec.start.y_m, spec.start.yaw_rad * 180 / M_PI, o.seed, o.domain);
  while (!g_stop) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  return 0;
}

}  // namespace

void add_run_commands(CLI::App& app, CLI::App& service) {
  g_run_cmd = app.add_subcommand("run",
                                 "run a plan program on the simulated robot: every service in one process over DDS, one line per cycle; writes "
                                 "beliefs, trajectories and a bird's-eye PNG to --out");
  g_run_cmd->add_option("program", g_run.program, "the program (.wp): robot, beliefs, goals and plans, e.g. examples/plans/find_world_frame.wp")
      ->check(CLI::ExistingFile);
  g_run_cmd->add_option("--plan", g_run.plan, "run this plan once instead of letting the goals choose");
  add_sim(g_run_cmd);
  g_run_cmd->add_option("--out", g_run.out, "folder for beliefs.db, beliefs.json, trajectories, birdseye.png, run.json")->capture_default_str();
  g_run_cmd->add_option("--resume", g_run.resume, "continue a stopped run from its --out folder (its beliefs.db and run.json)")->check(CLI::ExistingDirectory);
  g_run_cmd->add_option("--max-cycles", g_run.max_cycles, "stop after this many cycles")->check(CLI::PositiveNumber)->capture_default_str();
  g_run_cmd->add_option("--robot-id", g_run.robot_id, "the robot's id on DDS (default: the robot the program declares)");
  g_run_cmd->add_option("--serve-for", g_run.serve_for_s,
                        "after the run, stay in the fleet and serve the beliefs to peers this many seconds (Ctrl-C ends it)")
      ->check(CLI::NonNegativeNumber);
  g_run_cmd->add_option("--join", g_run.join,
                        "scenario 1 (thesis §5.5.1): take PEER's world-frame image, find that corner by image correlation (Eq. 5.6), "
                        "localize in PEER's world frame and adopt PEER's belief set instead of building one");
  add_domain(g_run_cmd);

  g_executor_cmd = service.add_subcommand("executor", "the plan executor alone: the BDI cycle over DDS (sensor, perception, beliefs, motion run elsewhere)");
  g_executor_cmd->add_option("program", g_run.program, "the program (.wp)")->required()->check(CLI::ExistingFile);
  g_executor_cmd->add_option("--plan", g_run.plan, "run this plan once instead of letting the goals choose");
  g_executor_cmd->add_option("--max-cycles", g_run.max_cycles, "stop after this many cycles")->check(CLI::PositiveNumber)->capture_default_str();
  g_executor_cmd->add_option("--robot-id", g_run.robot_id, "the robot's id on DDS (default: the robot the program declares)");
  g_executor_cmd->add_option("--out", g_run.out, "write the true and odometry trajectories (TUM) to this folder");
  g_executor_cmd->add_flag("--wait-for-services", g_run.wait_for_services, "when a service the cycle needs is gone, wait for it (default: stop and name it)");
  g_executor_cmd->add_option("--ack-timeout", g_run.ack_timeout_s, "seconds before an unanswered action is sent again")->check(CLI::PositiveNumber)->capture_default_str();
  g_executor_cmd->add_option("--liveness", g_run.liveness_s, "seconds of silence after which a service counts as gone")->check(CLI::PositiveNumber)->capture_default_str();
  add_domain(g_executor_cmd);

  g_motion_cmd = service.add_subcommand("motion", "the simulated iRobot Create: rotate and translate with Table 3.1 / Eq. 3.3 compensation, odometry by Algorithm 9");
  add_sim(g_motion_cmd);
  g_motion_cmd->add_option("--robot-id", g_run.robot_id, "the robot's id on DDS")->capture_default_str();
  add_domain(g_motion_cmd);
}

int run_run() {
  if (!g_run_cmd) return -1;
  std::signal(SIGINT, on_run_signal);
  std::signal(SIGTERM, on_run_signal);
  if (g_run_cmd->parsed()) return run_embedded();
  if (g_executor_cmd->parsed()) return run_service_executor();
  if (g_motion_cmd->parsed()) return run_service_motion();
  return -1;
}

}  // namespace wpca::app
