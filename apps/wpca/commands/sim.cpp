// `wpca sim WORLD.wp --out DIR [--pose x,y,yaw_deg]... [--random N] [--seed S]`:
// simulated Kinect v2 frames of a world, written as a recording folder.
// Exit status: 0 ok, 1 bad world or recording, 2 usage.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>

#include <fmt/format.h>

#include "options.hpp"
#include "registry.hpp"
#include "wpca/robot/pose_value.hpp"
#include "wpca/robot/recording.hpp"
#include "wpca/sensor/source.hpp"

namespace wpca::app {

namespace {

// Frames are held in memory before they are written (~1.5 MB each).
constexpr std::size_t kMaxFrames = 1000;

struct SimOptions {
  std::string world_path, world_name, robot_path, out = "recording";
  std::vector<std::string> poses;
  std::size_t random_count = 0;
  std::uint64_t seed = 1;
  bool no_noise = false;
};

class SimCommand final : public Command {
 public:
  std::string name() const override { return "sim"; }
  std::string summary() const override { return "render simulated Kinect v2 frames of a world into a recording folder"; }

  void configure(CLI::App& cmd) override {
    cmd.add_option("world", o_.world_path, "world file (.wp)")->required()->check(CLI::ExistingFile);
    cmd.add_option("--world-name", o_.world_name, "which world of the file (default: the first)");
    cmd.add_option("-o,--out", o_.out, "recording folder to write")->capture_default_str();
    cmd.add_option("--robot", o_.robot_path, "robot file whose camera_pose belief gives the Kinect mount (default: §3.4's mount)")
        ->check(CLI::ExistingFile);
    cmd.add_option("--pose", o_.poses, "robot pose x,y,yaw_deg (repeatable); default 1,1,-45");
    cmd.add_option("--random", o_.random_count, fmt::format("add N seeded random poses inside the room (at most {})", kMaxFrames))
        ->check(CLI::Range(std::size_t{0}, kMaxFrames));
    cmd.add_option("--seed", o_.seed, "seed of the noise and the random poses (0..2^64-1)")->check(seed_validator())->capture_default_str();
    cmd.add_flag("--no-noise", o_.no_noise, "ideal depth: no noise, dropout or grazing loss");
  }

  int run(const AppOptions&) override {
    sensor::SimSpec spec;
    spec.world_path = o_.world_path;
    spec.world_name = o_.world_name;
    spec.robot_path = o_.robot_path;
    spec.random_count = o_.random_count;
    spec.seed = o_.seed;
    spec.noise = !o_.no_noise;
    for (const auto& t : o_.poses) {
      auto p = sensor::parse_pose(t);
      if (!p) {
        std::cerr << fmt::format("wpca sim: --pose '{}' must be x,y,yaw_deg (finite metres, degrees)\n", t);
        return 2;
      }
      spec.poses.push_back(*p);
    }
    if (spec.poses.empty() && o_.random_count == 0) spec.poses.push_back({1.0, 1.0, -M_PI / 4});  // facing a corner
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
    auto written = robot::write_recording(o_.out, frames);
    if (!written) {
      std::cerr << "wpca sim: " << written.error().message << "\n";
      return 1;
    }
    std::ofstream(std::filesystem::path(o_.out) / "groundtruth.tum") << trajectory;
    std::cout << fmt::format("wrote {} frames of world '{}' to {}\n", *written, (*source)->world().name(), o_.out);
    return 0;
  }

 private:
  SimOptions o_;
};

}  // namespace

std::unique_ptr<Command> make_sim_command() { return std::make_unique<SimCommand>(); }

}  // namespace wpca::app
