#pragma once
// The fleet on the command line (issue 10; idl/README.md "Fleet"):
//   wpca fleet [--json]     the robots of a DDS domain, alive or gone
//   wpca fleet serve        a Discovery Server for networks without multicast
//   wpca fleet init|add|revoke|list DIR   the fleet's DDS Security PKI (issue 11)

#include <CLI/CLI.hpp>

namespace wpca::app {

void add_fleet_commands(CLI::App& app);
// Runs `fleet` if it was parsed (-1: not).
[[nodiscard]] int run_fleet();
// `wpca fleet init|add|revoke|list` was parsed: they manage a folder, no DDS (and no --security).
[[nodiscard]] bool fleet_admin_parsed();
// With --security: the fleet folder, so `wpca fleet` shows each robot's certificate expiry.
void set_fleet_folder(const std::string& dir);

}  // namespace wpca::app
