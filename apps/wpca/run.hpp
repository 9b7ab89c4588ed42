#pragma once
// The BDI brain on the command line (thesis §3.6.2 Algorithm 2; DESIGN.md §3):
//   wpca run FILE.wp              every service of one simulated robot in one
//                                 process, the plan executor choosing by goals
//   wpca service executor FILE    the executor alone (the other services run
//   wpca service motion           elsewhere on the same DDS domain)

#include <CLI/CLI.hpp>

namespace wpca::app {

// Adds `run` to `app` and `executor`, `motion` to the `service` subcommand.
void add_run_commands(CLI::App& app, CLI::App& service);
// Runs whichever was parsed (-1: none).
[[nodiscard]] int run_run();

}  // namespace wpca::app
