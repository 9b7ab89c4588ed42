// wpca — the robot side of WPCA: one command object per subcommand
// (commands/, listed in commands/registry.cpp); `wpca --help` lists them and
// `wpca COMMAND --help` gives each one's options and exit status.
// Exit status: 0 ok, 1 bad input (one line naming the file and field), 2 usage;
// `wpca run` and `wpca service executor` add their own (README).
#include <iostream>

#include <CLI/CLI.hpp>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include "command.hpp"
#include "signals.hpp"
#include "wpca/nodes/fleet_node.hpp"

namespace {

using namespace wpca;

void add_app_options(CLI::App& app, app::AppOptions& o) {
  // Every DDS command: a Discovery Server instead of multicast (issue 10).
  // Before the subcommands: they inherit fallthrough, so `wpca run ... --discovery-server X` reaches this option.
  app.add_option("--discovery-server", o.discovery_server,
                 "HOST[:PORT] of a Fast DDS Discovery Server (`wpca fleet serve`) for networks without multicast; every DDS command takes it")
      ->envname("WPCA_DISCOVERY_SERVER");
  // DDS Security (issue 11), opt-in: a fleet folder of `wpca fleet init`.
  app.add_option("--security", o.security_dir,
                 "DDS Security with this fleet folder (`wpca fleet init`): authenticated, access-controlled, encrypted; every DDS command takes it")
      ->envname("WPCA_SECURITY");
  app.add_option("--member", o.security_member,
                 "with --security: the fleet member to be (default: the robot's id; tools without a robot: operator)")
      ->envname("WPCA_MEMBER");
  app.add_flag("--udp-only", o.udp_only, "DDS over UDP only, no shared memory (network namespaces, packet captures)")->envname("WPCA_UDP_ONLY");
  app.fallthrough();
}

// The process's DDS settings, before any participant exists (-1: all set; else the exit status).
int apply_app_options(const app::AppOptions& o, const app::Command& command) {
  if (!o.discovery_server.empty()) {
    auto server = nodes::use_discovery_server(o.discovery_server);
    if (!server) {
      std::cerr << "wpca: --discovery-server: " << server.error().message << "\n";
      return 2;
    }
    std::cerr << "wpca: discovery through the Discovery Server at " << *server << "\n";
  }
  if (o.udp_only) nodes::use_udp_only();
  if (!o.security_dir.empty() && command.uses_security()) {
    auto security = nodes::use_security(o.security_dir, o.security_member);
    if (!security) {
      std::cerr << "wpca: --security: " << security.error().message << "\n";
      return 2;
    }
    std::cerr << "wpca: " << *security << "\n";
  } else if (!o.security_member.empty() && o.security_dir.empty()) {
    std::cerr << "wpca: --member needs --security DIR\n";
    return 2;
  }
  return -1;
}

int run(int argc, char** argv) {
  // Logs go to stderr: stdout is each command's output (a --json document, a
  // table), which a log line must never come ahead of (issue 22 §4). Fast
  // DDS's own log is routed there too (wpca::dds, participant.cpp).
  spdlog::set_default_logger(spdlog::stderr_color_mt("wpca"));
  spdlog::set_pattern("[%Y-%m-%d %H:%M:%S.%e] [%^%l%$] %v");
  CLI::App app{"wpca: the simulated Symmbot, its perception and its beliefs over DDS"};
  app.require_subcommand(1);
  app::AppOptions options;
  add_app_options(app, options);
  const app::Commands commands = app::make_commands();
  std::vector<std::pair<CLI::App*, app::Command*>> parsed_by;
  for (const auto& command : commands) parsed_by.emplace_back(app::add_command(app, *command), command.get());

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return 2;
  }
  for (const auto& [cmd, command] : parsed_by) {
    if (!cmd->parsed()) continue;
    if (const int status = apply_app_options(options, *command); status >= 0) return status;
    if (command->handles_stop_signals()) app::install_stop_handlers();
    return command->run(options);
  }
  return 2;  // require_subcommand(1): not reached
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
