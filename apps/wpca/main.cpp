// wpca — the robot side of WPCA.
//   wpca sim WORLD.wp --out DIR [--pose x,y,yaw_deg]... [--random N] [--seed S]
//       render simulated Kinect v2 frames into a recording folder
//   wpca perceive PATH [--camera FILE | --intrinsics fx,fy,cx,cy ...] [--first N --count N --stride N] [--png DIR]
//       print the WPs found in each frame of a recording or depth file; draw them as PNG (perceive.hpp)
//   wpca replay | service | beliefs | query   (brain.hpp: beliefs over DDS)
// Exit status: 0 ok, 1 bad input (one line naming the file and field), 2 usage.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "brain.hpp"
#include "run.hpp"
#include "fleet.hpp"
#include "wpca/nodes/fleet.hpp"
#include "options.hpp"
#include "perceive.hpp"
#include "wpca/perception/perception.hpp"
#include "wpca/robot/pose_value.hpp"
#include "wpca/robot/recording.hpp"
#include "wpca/robot/sim/drive.hpp"
#include "wpca/robot/sim/kinect.hpp"
#include "wpca/sensor/source.hpp"

namespace {

using namespace wpca;

// Frames are held in memory before they are written (~1.5 MB each).
constexpr std::size_t kMaxFrames = 1000;

int run_sim(const std::string& world_path, const std::string& world_name, const std::string& robot_path, const std::string& out,
            const std::vector<std::string>& pose_texts, std::size_t random_count, std::uint64_t seed, bool noise) {
  sensor::SimSpec spec;
  spec.world_path = world_path;
  spec.world_name = world_name;
  spec.robot_path = robot_path;
  spec.random_count = random_count;
  spec.seed = seed;
  spec.noise = noise;
  for (const auto& t : pose_texts) {
    auto p = sensor::parse_pose(t);
    if (!p) {
      std::cerr << fmt::format("wpca sim: --pose '{}' must be x,y,yaw_deg (finite metres, degrees)\n", t);
      return 2;
    }
    spec.poses.push_back(*p);
  }
  if (spec.poses.empty() && random_count == 0) spec.poses.push_back({1.0, 1.0, -M_PI / 4});  // facing a corner
  auto source = sensor::SimSource::open(spec);
  if (!source) {
    std::cerr << "wpca sim: " << source.error().message << "\n";
    return 1;
  }
  const auto& poses = (*source)->poses();
  if (poses.size() > kMaxFrames) {
    std::cerr << fmt::format("wpca sim: {} poses; at most {} frames fit in one recording\n", poses.size(), kMaxFrames);
    return 2;
  }
  std::vector<robot::DepthFrame> frames;
  std::string trajectory = "# timestamp tx ty tz qx qy qz qw (true world_T_robot)\n";
  for (std::size_t i = 0; i < poses.size(); ++i) {
    auto frame = (*source)->next();
    if (!frame || !*frame) {
      std::cerr << "wpca sim: " << (frame ? "the simulator stopped early" : frame.error().message) << "\n";
      return 1;
    }
    frames.push_back(std::move(**frame));
    trajectory += robot::tum_pose_line(frames.back().timestamp_s, frames.back().world_T_robot);
    std::cerr << fmt::format("\rwpca sim: frame {}/{} ({:.2f}, {:.2f}, {:.0f}°): {} valid pixels", i + 1, poses.size(), poses[i].x_m,
                             poses[i].y_m, poses[i].yaw_rad * 180 / M_PI, frames.back().valid_pixels());
  }
  std::cerr << "\n";
  auto written = robot::write_recording(out, frames);
  if (!written) {
    std::cerr << "wpca sim: " << written.error().message << "\n";
    return 1;
  }
  std::ofstream(std::filesystem::path(out) / "groundtruth.tum") << trajectory;
  std::cout << fmt::format("wrote {} frames of world '{}' to {}\n", *written, (*source)->world().name(), out);
  return 0;
}

int run(int argc, char** argv) {
  CLI::App app{"wpca: the simulated Symmbot, its perception and its beliefs over DDS"};
  app.require_subcommand(1);
  // Every DDS command: a Discovery Server instead of multicast (issue 10).
  // Before the subcommands: they inherit fallthrough, so `wpca run ... --discovery-server X` reaches this option.
  std::string discovery_server;
  app.add_option("--discovery-server", discovery_server,
                 "HOST[:PORT] of a Fast DDS Discovery Server (`wpca fleet serve`) for networks without multicast; every DDS command takes it")
      ->envname("WPCA_DISCOVERY_SERVER");
  // DDS Security (issue 11), opt-in: a fleet folder of `wpca fleet init`.
  std::string security_dir, security_member;
  bool udp_only = false;
  app.add_option("--security", security_dir,
                 "DDS Security with this fleet folder (`wpca fleet init`): authenticated, access-controlled, encrypted; every DDS command takes it")
      ->envname("WPCA_SECURITY");
  app.add_option("--member", security_member,
                 "with --security: the fleet member to be (default: the robot's id; tools without a robot: operator)")
      ->envname("WPCA_MEMBER");
  app.add_flag("--udp-only", udp_only, "DDS over UDP only, no shared memory (network namespaces, packet captures)")->envname("WPCA_UDP_ONLY");
  app.fallthrough();

  auto* sim = app.add_subcommand("sim", "render simulated Kinect v2 frames of a world into a recording folder");
  std::string world_path, world_name, robot_path, out = "recording";
  std::vector<std::string> poses;
  std::size_t random_count = 0;
  std::uint64_t seed = 1;
  bool no_noise = false;
  sim->add_option("world", world_path, "world file (.wp)")->required()->check(CLI::ExistingFile);
  sim->add_option("--world-name", world_name, "which world of the file (default: the first)");
  sim->add_option("-o,--out", out, "recording folder to write")->capture_default_str();
  sim->add_option("--robot", robot_path, "robot file whose camera_pose belief gives the Kinect mount (default: §3.4's mount)")
      ->check(CLI::ExistingFile);
  sim->add_option("--pose", poses, "robot pose x,y,yaw_deg (repeatable); default 1,1,-45");
  sim->add_option("--random", random_count, fmt::format("add N seeded random poses inside the room (at most {})", kMaxFrames))
      ->check(CLI::Range(std::size_t{0}, kMaxFrames));
  sim->add_option("--seed", seed, "seed of the noise and the random poses (0..2^64-1)")->check(app::seed_validator())->capture_default_str();
  sim->add_flag("--no-noise", no_noise, "ideal depth: no noise, dropout or grazing loss");

  app::PerceiveOptions perceive_options;
  app::add_perceive_command(app, perceive_options);

  CLI::App* service = app::add_brain_commands(app);
  app::add_run_commands(app, *service);
  app::add_fleet_commands(app);

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return 2;
  }
  if (!discovery_server.empty()) {
    auto server = nodes::use_discovery_server(discovery_server);
    if (!server) {
      std::cerr << "wpca: --discovery-server: " << server.error().message << "\n";
      return 2;
    }
    std::cerr << "wpca: discovery through the Discovery Server at " << *server << "\n";
  }
  if (udp_only) nodes::use_udp_only();
  if (!security_dir.empty() && !app::fleet_admin_parsed()) {
    auto security = nodes::use_security(security_dir, security_member);
    if (!security) {
      std::cerr << "wpca: --security: " << security.error().message << "\n";
      return 2;
    }
    app::set_fleet_folder(security_dir);
    std::cerr << "wpca: " << *security << "\n";
  } else if (!security_member.empty() && security_dir.empty()) {
    std::cerr << "wpca: --member needs --security DIR\n";
    return 2;
  }
  if (const int status = app::run_fleet(); status >= 0) return status;
  if (const int status = app::run_run(); status >= 0) return status;
  if (const int status = app::run_brain(); status >= 0) return status;
  if (sim->parsed()) return run_sim(world_path, world_name, robot_path, out, poses, random_count, seed, !no_noise);
  return app::run_perceive(perceive_options);
}

}  // namespace

int main(int argc, char** argv) {
  // Readers return errors; this is the last line of defence: one line, exit 1, never an abort.
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "wpca: error: " << e.what() << "\n";
  } catch (...) {
    std::cerr << "wpca: error: unknown exception\n";
  }
  return 1;
}
