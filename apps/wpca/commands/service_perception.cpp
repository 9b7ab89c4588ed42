// `wpca service perception`: depth frames in, WP sets out (planes, lines, points, the world frame).
#include <iostream>

#include <fmt/format.h>

#include "brain_common.hpp"
#include "registry.hpp"
#include "wpca/nodes/perception_node.hpp"
#include "wpca/robot/robot.hpp"

namespace wpca::app {

namespace {

class ServicePerceptionCommand final : public Command {
 public:
  std::string name() const override { return "perception"; }
  std::string summary() const override { return "turn depth frames into WP sets (planes, lines, points, the world frame)"; }
  void configure(CLI::App& cmd) override {
    add_segmenter(cmd, segmenter_);
    cmd.add_option("--robot", robot_file_, "robot file (its robot name is the default --robot-id)")->check(CLI::ExistingFile)->capture_default_str();
    add_domain(cmd, domain_);
    add_robot_id(cmd, robot_id_);
  }
  bool handles_stop_signals() const override { return true; }
  int run(const AppOptions&) override {
    const nodes::NodeOptions node{domain_, robot_id_or_default(robot_file_, robot_id_)};
    robot::RobotConfig config;
    config.node = node;
    config.perception = perception_config(segmenter_);
    config.on_percept = [](const nodes::PerceptionProgress& p) {
      if (!p.rejected.empty()) std::cout << fmt::format("frame {} rejected: {}\n", p.seq, p.rejected) << std::flush;
      else
        std::cout << fmt::format("frame {}: {} planes, {} lines, {} points{}\n", p.seq, p.planes, p.lines, p.points, p.world_frame ? ", world frame" : "")
                  << std::flush;
    };
    auto services = robot::make_robot(std::move(config));
    if (!services) return std::cerr << "wpca service perception: " << services.error().message << "\n", 1;
    wait_for_stop(fmt::format("wpca service perception: robot '{}'", node.robot_id), domain_);
    return 0;
  }

 private:
  std::string segmenter_ = "organized";
  std::string robot_file_ = default_robot_file();
  int domain_ = default_domain();
  std::string robot_id_;
};

}  // namespace

std::unique_ptr<Command> make_service_perception_command() { return std::make_unique<ServicePerceptionCommand>(); }

}  // namespace wpca::app
