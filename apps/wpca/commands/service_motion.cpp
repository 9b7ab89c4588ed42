// `wpca service motion`: the simulated iRobot Create as its own process.
#include <chrono>
#include <cmath>
#include <iostream>
#include <thread>

#include <fmt/format.h>

#include "brain_common.hpp"
#include "registry.hpp"
#include "wpca/robot/robot.hpp"
#include "run_common.hpp"
#include "signals.hpp"
#include "wpca/nodes/sim_robot_spec.hpp"
#include "wpca/sensor/source.hpp"

namespace wpca::app {

namespace {

class ServiceMotionCommand final : public Command {
 public:
  std::string name() const override { return "motion"; }
  std::string summary() const override {
    return "the simulated iRobot Create: rotate and translate with Table 3.1 / Eq. 3.3 compensation, odometry by Algorithm 9";
  }
  void configure(CLI::App& cmd) override {
    add_sim(cmd, sim_);
    cmd.add_option("--robot-id", robot_id_, "the robot's id on DDS")->capture_default_str();
    add_domain(cmd, domain_);
  }
  bool handles_stop_signals() const override { return true; }
  int run(const AppOptions&) override;

 private:
  SimOptions sim_;
  std::string robot_id_;
  int domain_ = default_domain();
};

int ServiceMotionCommand::run(const AppOptions&) {
  const SimOptions& o = sim_;
  if (auto d = check_domain(domain_); !d) return std::cerr << "wpca service motion: " << d.error().message << "\n", kExitError;
  auto world = robot::sim::World::load(o.world, o.world_name);
  if (!world) return std::cerr << "wpca service motion: " << world.error().message << "\n", kExitError;
  nodes::SimRobotSpec spec;
  spec.world_path = o.world;
  spec.world_name = o.world_name;
  spec.seed = o.seed;
  if (!o.start.empty()) {
    auto p = parse_start(o.start);
    if (!p) return std::cerr << "wpca service motion: " << p.error().message << "\n", kExitError;
    if (auto free = robot::sim::check_start(*world, *p, robot_radius_m()); !free)
      return std::cerr << "wpca service motion: --start: " << free.error().message << "\n", kExitError;
    spec.start = *p;
  } else {
    const auto poses = sensor::random_poses(*world, 1, o.seed);
    if (poses.empty()) return std::cerr << "wpca service motion: no free start pose\n", kExitError;
    spec.start = poses.front();
  }
  const std::string robot_id = robot_id_.empty() ? "symmbot" : robot_id_;
  robot::RobotConfig config;
  config.node = {domain_, robot_id};
  config.motion = spec;
  auto services = robot::make_robot(std::move(config));
  if (!services) return std::cerr << "wpca service motion: " << services.error().message << "\n", kExitError;
  std::cerr << fmt::format("wpca service motion: simulated Create of '{}' in world '{}' from ({:.2f}, {:.2f}, {:.0f} deg), seed {}, DDS domain {}; Ctrl-C to stop\n",
                           robot_id, world->name(), spec.start.x_m, spec.start.y_m, spec.start.yaw_rad * 180 / M_PI, o.seed, domain_);
  while (!stop_requested()) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  return 0;  // a service's end is Ctrl-C
}

}  // namespace

std::unique_ptr<Command> make_service_motion_command() { return std::make_unique<ServiceMotionCommand>(); }

}  // namespace wpca::app
