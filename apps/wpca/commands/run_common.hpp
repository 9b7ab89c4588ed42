#pragma once
// What `wpca run` and `wpca service executor|motion` share (thesis §3.6.2
// Algorithm 2; DESIGN.md §3): the simulated robot's options, exit statuses,
// the start pose, one line per BDI cycle.

#include <cstdint>
#include <filesystem>
#include <string>
#include <variant>

#include <CLI/CLI.hpp>

#include "wpca/core/expected.hpp"
#include "wpca/executor/executor.hpp"
#include "wpca/robot/sim/drive.hpp"
#include "wpca/robot/sim/world.hpp"

namespace wpca::lang {
struct Program;
}

namespace wpca::app {

// --- exit status (README, `wpca run --help`) -------------------------------------

// 0 only when the program finished; each other way a run ends has its code.
inline constexpr int kExitFinished = 0;     // terminated (belief 7) or, with --plan, the plan done
inline constexpr int kExitError = 1;        // the program failed, no goal applies, a run refused at start, output not written
inline constexpr int kExitAmbiguous = 3;    // --join: two corners look alike (exit 2 is CLI11's, command-line usage)
inline constexpr int kExitCycleLimit = 4;   // --max-cycles reached
inline constexpr int kExitServiceGone = 5;  // a service the cycle needs is gone (or never answered)
// Interrupted: 128 + the signal, as shells report it (130 Ctrl-C, 143 SIGTERM): interrupted_status() in signals.hpp.

// How an executor's run ended, as an exit status.
[[nodiscard]] int exit_status(executor::Finish finish, bool service_gone);

// The simulated world and where in it the robot starts (run, service motion).
struct SimOptions {
  std::string world = default_world_file();
  std::string world_name;
  std::string start;  // x,y,yaw_deg; empty: a seeded random pose
  std::uint64_t seed = 1;
  bool no_noise = false;
  [[nodiscard]] static std::string default_world_file();  // the lab, beside the binaries
};
void add_sim(CLI::App& cmd, SimOptions& o);

// The robot the program declares (empty: none).
[[nodiscard]] std::string robot_name(const lang::Program& program);
// --start x,y,yaw_deg: finite, the yaw within one turn either way (the world check comes with the world).
[[nodiscard]] Expected<robot::sim::Pose2> parse_start(const std::string& text);
[[nodiscard]] double robot_radius_m();
[[nodiscard]] Expected<std::monostate> check_domain(int domain);

// One line per cycle: cycle, goal / plan / state, action, beliefs.
void print_cycle(const executor::CycleReport& r, const executor::BeliefView& view);

bool write_text(const std::filesystem::path& path, const std::string& text);

}  // namespace wpca::app
