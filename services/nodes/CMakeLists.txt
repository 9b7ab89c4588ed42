find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
find_package(Threads REQUIRED)

# The thin DDS adapters of the services (DESIGN.md §2): sensor, perception,
# beliefs, and the query client. Fast DDS stays inside src/; the public
# header (wpca/nodes/nodes.hpp) names only library types.
add_library(wpca_nodes
  src/common.cpp src/convert.cpp
  src/sensor_node.cpp src/perception_node.cpp src/beliefs_node.cpp src/query_client.cpp
  src/robot_nodes.cpp src/executor_node.cpp src/fleet_node.cpp src/fleet_sync.cpp)
add_library(wpca::nodes ALIAS wpca_nodes)
target_include_directories(wpca_nodes PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(wpca_nodes
  PUBLIC wpca::core wpca::perception wpca::beliefs wpca::sensor wpca::executor wpca::motion wpca::robot_sim
  PRIVATE wpca::dds wpca::belief_db wpca::sharing wpca::security spdlog::spdlog fmt::fmt Threads::Threads $<BUILD_INTERFACE:wpca::warnings>)
