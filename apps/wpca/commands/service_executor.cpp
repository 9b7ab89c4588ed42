// `wpca service executor FILE`: the plan executor alone, the BDI cycle over
// DDS (sensor, perception, beliefs and motion run elsewhere on the domain).
#include <filesystem>
#include <iostream>

#include <fmt/format.h>

#include "brain_common.hpp"
#include "registry.hpp"
#include "wpca/robot/robot.hpp"
#include "report.hpp"
#include "run_common.hpp"
#include "signals.hpp"
#include "options.hpp"
#include "wpca/nodes/executor_node.hpp"

namespace wpca::app {

namespace {

namespace fs = std::filesystem;

constexpr const char* kExecutorExitHelp =
    "Exit status: 0 the program finished (terminated, or the --plan done); 1 the program failed or was refused at start; 2 command-line "
    "usage; 3 ambiguous world-frame match; 4 --max-cycles reached; 5 a service is gone (or the belief store never answered); 130 interrupted "
    "(143 on SIGTERM).";

struct ExecutorOptions {
  std::string program;
  std::string plan;
  std::uint64_t max_cycles = 400;
  std::string robot_id;
  std::string out;  // empty: no trajectories written
  bool wait_for_services = false;
  double ack_timeout_s = 5.0;
  double liveness_s = 3.0;
  int domain = default_domain();
};

class ServiceExecutorCommand final : public Command {
 public:
  std::string name() const override { return "executor"; }
  std::string summary() const override {
    return "the plan executor alone: the BDI cycle over DDS (sensor, perception, beliefs, motion run elsewhere)";
  }
  void configure(CLI::App& cmd) override {
    cmd.add_option("program", o_.program, "the program (.wp)")->required()->check(CLI::ExistingFile);
    cmd.add_option("--plan", o_.plan, "run this plan once instead of letting the goals choose");
    cmd.add_option("--max-cycles", o_.max_cycles, "stop after this many cycles (exit 4)")->check(count_range(1, 1000000000))->capture_default_str();
    cmd.add_option("--robot-id", o_.robot_id, "the robot's id on DDS (default: the robot the program declares)");
    cmd.add_option("--out", o_.out, "write the true and odometry trajectories (TUM) to this folder");
    cmd.add_flag("--wait-for-services", o_.wait_for_services, "when a service the cycle needs is gone, wait for it (default: stop and name it)");
    cmd.add_option("--ack-timeout", o_.ack_timeout_s, "seconds before an unanswered action is sent again")
        ->check(finite_range(0, 3600, true))
        ->capture_default_str();
    cmd.add_option("--liveness", o_.liveness_s, "seconds of silence after which a service counts as gone")
        ->check(finite_range(0, 3600, true))
        ->capture_default_str();
    add_domain(cmd, o_.domain);
    cmd.footer(kExecutorExitHelp);
  }
  bool handles_stop_signals() const override { return true; }
  int run(const AppOptions&) override;

 private:
  ExecutorOptions o_;
};

int ServiceExecutorCommand::run(const AppOptions&) {
  const ExecutorOptions& o = o_;
  if (auto d = check_domain(o.domain); !d) return std::cerr << "wpca service executor: " << d.error().message << "\n", kExitError;
  auto loaded = executor::load_program(o.program);
  if (!loaded) {
    std::cerr << loaded.error().message << "\n";
    return std::cerr << fmt::format("wpca service executor: {} does not compile; nothing was run\n", o.program), kExitError;
  }
  const std::string robot_id = o.robot_id.empty() ? robot_name(loaded->program) : o.robot_id;
  if (robot_id.empty()) return std::cerr << "wpca service executor: the program declares no robot; give --robot-id\n", kExitError;
  executor::ExecutorOptions xo;
  xo.plan = o.plan;
  xo.max_cycles = o.max_cycles;
  if (auto checked = executor::Executor::check(loaded->plans, xo); !checked)
    return std::cerr << "wpca service executor: " << checked.error().message << "; nothing was run\n", kExitError;
  nodes::ExecutorNodeOptions eo;
  eo.ack_timeout = std::chrono::milliseconds(static_cast<long>(o.ack_timeout_s * 1000));
  eo.liveness_timeout = std::chrono::milliseconds(static_cast<long>(o.liveness_s * 1000));
  eo.wait_for_lost_services = o.wait_for_services;
  robot::RobotConfig config;
  config.node = {o.domain, robot_id};
  config.executor = eo;
  auto services = robot::make_robot(std::move(config));
  if (!services) return std::cerr << "wpca service executor: " << services.error().message << "\n", kExitError;
  nodes::ExecutorNode* const node = (*services)->executor();
  std::cerr << fmt::format("wpca service executor: {} for robot '{}' on DDS domain {}; waiting for its belief store\n", o.program, robot_id, o.domain);
  auto last = node->wait_for_store();
  if (!last) return std::cerr << "wpca service executor: " << last.error().message << "\n", stop_requested() ? interrupted_status() : kExitServiceGone;
  xo.first_seq = *last + 1;
  auto brain = executor::Executor::create(loaded->plans, node->ports(), xo);
  if (!brain) return std::cerr << "wpca service executor: " << brain.error().message << "\n", kExitError;
  const auto& view = node->ports().beliefs();
  const auto finish = (*brain)->run(
      [&](const executor::CycleReport& r) {
        print_cycle(r, view);
        node->publish_status(r, false, "");
      },
      [] { return stop_requested(); });
  executor::CycleReport last_report;
  last_report.seq = (*brain)->next_seq() - 1;
  node->publish_status(last_report, true, (*brain)->why());
  std::cout << fmt::format("wpca service executor: {} after {} cycles: {}\n", executor::finish_name(finish), (*brain)->cycles(), (*brain)->why());
  if (!o.out.empty()) {
    std::error_code ec;
    fs::create_directories(o.out, ec);
    std::vector<report::Stamped> truth, odometry;
    for (const auto& t : node->truth()) truth.push_back({static_cast<double>(t.seq), t.pose});
    for (const auto& t : node->odometry()) odometry.push_back({static_cast<double>(t.seq), t.pose});
    write_text(fs::path(o.out) / "trajectory_true.tum", report::tum_trajectory(truth, "true world_T_robot in the simulator's frame, by cycle"));
    write_text(fs::path(o.out) / "trajectory_odometry.tum", report::tum_trajectory(odometry, "odometry odom_T_robot, by cycle"));
  }
  return exit_status(finish, (*brain)->failed_in_ports());
}

}  // namespace

std::unique_ptr<Command> make_service_executor_command() { return std::make_unique<ServiceExecutorCommand>(); }

}  // namespace wpca::app
