#pragma once
// The fleet on the command line (issue 10; idl/README.md "Fleet"):
//   wpca fleet [--json]     the robots of a DDS domain, alive or gone
//   wpca fleet serve        a Discovery Server for networks without multicast

#include <CLI/CLI.hpp>

namespace wpca::app {

void add_fleet_commands(CLI::App& app);
// Runs `fleet` if it was parsed (-1: not).
[[nodiscard]] int run_fleet();

}  // namespace wpca::app
