// `wpca service sensor`: depth frames of a recording or a simulated world in
// lockstep with the store, or (--on-actions) the brain's simulated Kinect.
#include <iostream>

#include <fmt/format.h>

#include "brain_common.hpp"
#include "registry.hpp"
#include "wpca/nodes/sensor_node.hpp"
#include "wpca/nodes/sim_robot_spec.hpp"
#include "wpca/robot/robot.hpp"
#include "signals.hpp"
#include "wpca/robot/pose_value.hpp"
#include "wpca/robot/sim/world.hpp"

namespace wpca::app {

namespace {

struct SensorCommandOptions {
  SourceOptions source;
  std::string robot_file = default_robot_file();
  // Render on the executor's take-data actions.
  bool on_actions = false;
  std::string start;
  int domain = default_domain();
  std::string robot_id;
};

class ServiceSensorCommand final : public Command {
 public:
  std::string name() const override { return "sensor"; }
  std::string summary() const override { return "publish depth frames of a recording or a simulated world, in lockstep with the store"; }
  void configure(CLI::App& cmd) override {
    add_source(cmd, o_.source);
    cmd.add_option("--robot", o_.robot_file, "robot file (its robot name is the default --robot-id; its mount for --world)")
        ->check(CLI::ExistingFile)->capture_default_str();
    cmd.add_flag("--on-actions", o_.on_actions,
                 "with --world: render a frame on each take-data action of a plan executor (`wpca service executor`), at the pose "
                 "the motion service reports, instead of replaying --pose/--random");
    cmd.add_option("--start", o_.start, "with --on-actions: the start pose x,y,yaw_deg (default: random by --seed; give the motion service the same)");
    add_domain(cmd, o_.domain);
    add_robot_id(cmd, o_.robot_id);
  }
  bool handles_stop_signals() const override { return true; }
  int run(const AppOptions&) override { return o_.on_actions ? run_on_actions() : run_frames(); }

 private:
  int run_frames();
  int run_on_actions();
  SensorCommandOptions o_;
};

int ServiceSensorCommand::run_frames() {
  auto source = open_source(o_.source, o_.robot_file, "wpca service sensor");
  if (!source) return std::cerr << "wpca service sensor: " << source.error().message << "\n", 1;
  const nodes::NodeOptions node{o_.domain, robot_id_or_default(o_.robot_file, o_.robot_id)};
  std::cerr << fmt::format("wpca service sensor: {} ({} frames) as robot '{}', DDS domain {}\n", (*source)->describe(), (*source)->size(),
                           node.robot_id, node.domain_id);
  robot::RobotConfig config;
  config.node = node;
  config.frames = std::move(*source);
  config.frame_options = sensor_options(o_.source);
  config.on_frame_sent = [](const nodes::SensorProgress& p) {
    std::cout << fmt::format("frame {}/{} sent{}\n", p.seq, p.total, p.resends > 0 ? fmt::format(" ({} resends)", p.resends) : "") << std::flush;
  };
  auto services = robot::make_robot(std::move(config));
  if (!services) return std::cerr << "wpca service sensor: " << services.error().message << "\n", 1;
  auto sent = (*services)->frames()->wait_done([] { return stop_requested(); });
  if (!sent) return std::cerr << "wpca service sensor: " << sent.error().message << "\n", stop_requested() ? 0 : 1;
  std::cerr << fmt::format("wpca service sensor: {} frames acknowledged\n", *sent);
  return 0;
}

// The brain's sensor: frames when the executor asks (ACTION_TAKE_DATA), at
// the pose the motion service reports.
int ServiceSensorCommand::run_on_actions() {
  const SourceOptions& s = o_.source;
  if (s.world.empty()) return std::cerr << "wpca service sensor: --on-actions needs --world FILE\n", 1;
  auto world = robot::sim::World::load(s.world, s.world_name);
  if (!world) return std::cerr << "wpca service sensor: " << world.error().message << "\n", 1;
  nodes::SimRobotSpec spec;
  spec.world_path = s.world;
  spec.world_name = s.world_name;
  spec.seed = s.seed;
  spec.noise = !s.no_noise;
  auto mount = robot::load_camera_pose(o_.robot_file);
  if (!mount) return std::cerr << "wpca service sensor: " << mount.error().message << "\n", 1;
  spec.robot_T_camera = *mount;
  if (!o_.start.empty()) {
    auto p = sensor::parse_pose(o_.start);
    if (!p) return std::cerr << fmt::format("wpca service sensor: --start '{}' must be x,y,yaw_deg\n", o_.start), 1;
    spec.start = *p;
  } else {
    const auto poses = sensor::random_poses(*world, 1, s.seed);
    if (poses.empty()) return std::cerr << "wpca service sensor: no free start pose\n", 1;
    spec.start = poses.front();
  }
  const nodes::NodeOptions node{o_.domain, robot_id_or_default(o_.robot_file, o_.robot_id)};
  robot::RobotConfig config;
  config.node = node;
  config.sim_sensor = spec;
  auto services = robot::make_robot(std::move(config));
  if (!services) return std::cerr << "wpca service sensor: " << services.error().message << "\n", 1;
  wait_for_stop(fmt::format("wpca service sensor: simulated Kinect of '{}' in world '{}', rendering on the executor's actions", node.robot_id,
                            world->name()),
                o_.domain);
  return 0;
}

}  // namespace

std::unique_ptr<Command> make_service_sensor_command() { return std::make_unique<ServiceSensorCommand>(); }

}  // namespace wpca::app
