#pragma once
// The one place `wpca` handles SIGINT and SIGTERM: a command that stops
// cleanly (saving what it holds) installs the handlers and polls
// stop_requested(); the others keep the default (the process ends at once).

namespace wpca::app {

// Ctrl-C and SIGTERM set the stop flag instead of ending the process.
void install_stop_handlers();
// A stop signal arrived.
[[nodiscard]] bool stop_requested();
// The exit status of a command interrupted by a stop signal: 128 + its number
// as shells report it: 130 for SIGINT (Ctrl-C), 143 for SIGTERM.
[[nodiscard]] int interrupted_status();

}  // namespace wpca::app
