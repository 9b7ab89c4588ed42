#pragma once
// One `wpca` subcommand (issue 20 §3): its name and one-line summary, the
// options it adds to its own CLI11 subcommand (held in the command object,
// never in a global), and what it does once parsed. commands/registry.cpp
// lists them all; main.cpp adds each in that order and runs the one parsed.

#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace wpca::app {

// The options every command takes before its name (`wpca --security DIR run ...`).
struct AppOptions {
  std::string discovery_server;  // --discovery-server HOST[:PORT]
  std::string security_dir;      // --security DIR (a `wpca fleet init` folder)
  std::string security_member;   // --member NAME
  bool udp_only = false;         // --udp-only
};

class Command {
 public:
  Command() = default;
  Command(const Command&) = delete;
  Command& operator=(const Command&) = delete;
  virtual ~Command() = default;

  [[nodiscard]] virtual std::string name() const = 0;
  // The one line `wpca --help` shows.
  [[nodiscard]] virtual std::string summary() const = 0;
  // Adds the options (and any nested subcommands) to `cmd`, the subcommand `name()`.
  virtual void configure(CLI::App& cmd) = 0;
  // Runs the command once its subcommand was parsed: the process's exit status.
  [[nodiscard]] virtual int run(const AppOptions& app) = 0;
  // After parsing: whether the process's DDS settings (--security, --member)
  // apply. Commands that only manage files (`wpca fleet init|add|revoke|list`) say no.
  [[nodiscard]] virtual bool uses_security() const { return true; }
  // Ctrl-C and SIGTERM end it cleanly (it polls stop_requested(), signals.hpp)
  // instead of ending the process at once.
  [[nodiscard]] virtual bool handles_stop_signals() const { return false; }
};

using Commands = std::vector<std::unique_ptr<Command>>;

// Every `wpca` subcommand, in the order `wpca --help` lists them (commands/registry.cpp).
[[nodiscard]] Commands make_commands();
// The subcommands of `wpca service` (one service as its own process).
[[nodiscard]] Commands make_service_commands();

// Adds `command` as a subcommand of `parent` and configures it.
CLI::App* add_command(CLI::App& parent, Command& command);

}  // namespace wpca::app
