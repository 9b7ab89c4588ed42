// The one table of `wpca` subcommands: a new subcommand is a file in this
// folder with its make_*_command() (declared in registry.hpp), a line here and
// its file in apps/wpca/CMakeLists.txt.
#include "registry.hpp"

namespace wpca::app {

Commands make_commands() {
  Commands c;
  c.push_back(make_sim_command());
  c.push_back(make_perceive_command());
  c.push_back(make_replay_command());
  c.push_back(make_service_command());
  c.push_back(make_beliefs_command());
  c.push_back(make_query_command());
  c.push_back(make_run_command());
  c.push_back(make_fleet_command());
  return c;
}

Commands make_service_commands() {
  Commands c;
  c.push_back(make_service_sensor_command());
  c.push_back(make_service_perception_command());
  c.push_back(make_service_beliefs_command());
  c.push_back(make_service_executor_command());
  c.push_back(make_service_motion_command());
  return c;
}

CLI::App* add_command(CLI::App& parent, Command& command) {
  CLI::App* cmd = parent.add_subcommand(command.name(), command.summary());
  command.configure(*cmd);
  return cmd;
}

}  // namespace wpca::app
