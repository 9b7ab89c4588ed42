#pragma once
// Every DDS adapter around the service libraries (DESIGN.md §2-§3), one
// header each: include the one you use. This umbrella is for code that uses
// most of them. Each node owns its participant and one worker thread;
// destroying it stops the thread and deletes the participant. No DDS type
// appears in any of them: the libraries and the `wpca` command stay free of
// Fast DDS headers.

#include "wpca/nodes/beliefs_node.hpp"     // wpca::beliefs_node
#include "wpca/nodes/executor_node.hpp"    // wpca::executor_node
#include "wpca/nodes/fleet_node.hpp"       // wpca::fleet_node
#include "wpca/nodes/motion_node.hpp"      // wpca::motion_node
#include "wpca/nodes/node_options.hpp"
#include "wpca/nodes/perception_node.hpp"  // wpca::perception_node
#include "wpca/nodes/query_client.hpp"     // wpca::query_client
#include "wpca/nodes/sensor_node.hpp"      // wpca::sensor_node (recordings)
#include "wpca/nodes/sim_robot_spec.hpp"
#include "wpca/nodes/sim_sensor_node.hpp"  // wpca::sensor_node (the simulated Kinect)
