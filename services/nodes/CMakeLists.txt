find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
find_package(Threads REQUIRED)

# The thin DDS adapters of the services (DESIGN.md §2), one target per
# service, each with its own public header (wpca/nodes/<name>.hpp; nodes.hpp
# includes them all): each reads its inputs off the wire, calls its service's
# stage (the same one services/embedded calls in process) and writes the
# result. Fast DDS stays inside src/; the public headers name only library
# types, and each adapter links publicly only the libraries its header names.

# The headers' folder and what every one of them names (NodeOptions, Expected).
add_library(wpca_nodes_api INTERFACE)
add_library(wpca::nodes_api ALIAS wpca_nodes_api)
target_include_directories(wpca_nodes_api INTERFACE $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(wpca_nodes_api INTERFACE wpca::core)

# The adapters' common part (private to them): participants' helpers
# (common.hpp) and the wire <-> value type conversions (convert.hpp).
# refusal.hpp: why DDS Security keeps a participant apart (issue 22 §5), for the "nobody answered" errors.
add_library(wpca_nodes_common STATIC src/common.cpp src/convert.cpp src/refusal.cpp)
target_include_directories(wpca_nodes_common PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/src>)
target_link_libraries(wpca_nodes_common
  PUBLIC wpca::nodes_api wpca::core wpca::perception wpca::beliefs wpca::sensor wpca::executor wpca::motion wpca::robot_sim wpca::robot_frames
         wpca::dds spdlog::spdlog fmt::fmt Threads::Threads
  PRIVATE wpca::security $<BUILD_INTERFACE:wpca::warnings>)

# wpca_nodes_adapter(NAME SOURCES... [API libs...] [DEPENDS libs...]): one
# service's adapter; API: what its public header names, DEPENDS: what only its sources use.
function(wpca_nodes_adapter name)
  cmake_parse_arguments(ARG "" "" "SOURCES;API;DEPENDS" ${ARGN})
  add_library(wpca_${name} STATIC ${ARG_SOURCES})
  add_library(wpca::${name} ALIAS wpca_${name})
  target_link_libraries(wpca_${name}
    PUBLIC wpca::nodes_api ${ARG_API}
    PRIVATE wpca_nodes_common ${ARG_DEPENDS} $<BUILD_INTERFACE:wpca::warnings>)
endfunction()

# Recordings (sensor_node.hpp) and the simulated Kinect (sim_sensor_node.hpp, sim_robot_spec.hpp).
wpca_nodes_adapter(sensor_node SOURCES src/sensor_node.cpp src/sim_sensor_node.cpp
  API wpca::sensor wpca::motion wpca::robot_frames wpca::robot_sim)
wpca_nodes_adapter(perception_node SOURCES src/perception_node.cpp API wpca::perception)
wpca_nodes_adapter(beliefs_node SOURCES src/beliefs_node.cpp API wpca::beliefs DEPENDS wpca::belief_db)
wpca_nodes_adapter(motion_node SOURCES src/motion_node.cpp  # the simulated Create
  API wpca::motion wpca::robot_frames wpca::robot_sim)
wpca_nodes_adapter(executor_node SOURCES src/executor_node.cpp API wpca::executor DEPENDS wpca::sharing)
wpca_nodes_adapter(fleet_node SOURCES src/fleet_node.cpp src/fleet_sync.cpp  # FleetSync drives a BeliefsNode
  API wpca::beliefs DEPENDS wpca::beliefs_node wpca::belief_db wpca::sharing wpca::security)
wpca_nodes_adapter(query_client SOURCES src/query_client.cpp API wpca::beliefs)

# Every adapter: what the `wpca` command and the tests link.
add_library(wpca_nodes INTERFACE)
add_library(wpca::nodes ALIAS wpca_nodes)
target_link_libraries(wpca_nodes INTERFACE
  wpca::sensor_node wpca::perception_node wpca::beliefs_node wpca::motion_node wpca::executor_node wpca::fleet_node wpca::query_client)
