#pragma once
// The factories of every `wpca` subcommand, one per file of this folder;
// registry.cpp puts them in the table main.cpp iterates.
#include <memory>

#include "command.hpp"

namespace wpca::app {

std::unique_ptr<Command> make_sim_command();       // sim.cpp
std::unique_ptr<Command> make_perceive_command();  // perceive.cpp
std::unique_ptr<Command> make_replay_command();    // replay.cpp
std::unique_ptr<Command> make_service_command();   // service.cpp: the `service` group
std::unique_ptr<Command> make_beliefs_command();   // beliefs.cpp
std::unique_ptr<Command> make_query_command();     // query.cpp
std::unique_ptr<Command> make_run_command();       // run.cpp
std::unique_ptr<Command> make_fleet_command();     // fleet.cpp

std::unique_ptr<Command> make_service_sensor_command();      // service_sensor.cpp
std::unique_ptr<Command> make_service_perception_command();  // service_perception.cpp
std::unique_ptr<Command> make_service_beliefs_command();     // service_beliefs.cpp
std::unique_ptr<Command> make_service_executor_command();    // service_executor.cpp
std::unique_ptr<Command> make_service_motion_command();      // service_motion.cpp

}  // namespace wpca::app
