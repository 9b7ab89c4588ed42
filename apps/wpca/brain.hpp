#pragma once
// The DDS commands of `wpca` (thesis §3.6.4-§3.6.5; DESIGN.md §3):
//   wpca replay       sensor -> perception -> beliefs in one process
//   wpca service X    one service (sensor, perception or beliefs) as its own process
//   wpca beliefs      print a running store's beliefs
//   wpca query 'WP'   ask a running store a shape query

#include <CLI/CLI.hpp>

namespace wpca::app {

// Adds the subcommands (returns `service`, which run.hpp extends); `run_brain`
// runs whichever was parsed (-1: none).
CLI::App* add_brain_commands(CLI::App& app);
[[nodiscard]] int run_brain();

}  // namespace wpca::app
