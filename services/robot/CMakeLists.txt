# The composition root of one robot (make_robot, issue 20 §3): which services
# a process runs and how they are put together, over the nodes of services/nodes
# (every adapter but the query client, which no robot runs).
add_library(wpca_robot src/robot.cpp)
add_library(wpca::robot ALIAS wpca_robot)
target_compile_features(wpca_robot PUBLIC cxx_std_20)
target_include_directories(wpca_robot PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(wpca_robot
  PUBLIC wpca::core wpca::sensor_node wpca::perception_node wpca::beliefs_node wpca::motion_node wpca::executor_node wpca::fleet_node wpca::embedded wpca::executor wpca::beliefs wpca::belief_db wpca::perception wpca::sensor
  PRIVATE wpca::dds $<BUILD_INTERFACE:wpca::warnings>)
