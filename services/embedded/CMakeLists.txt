find_package(fmt REQUIRED)

# One simulated robot's whole brain in one process, without DDS
# (executor::Ports over the simulator, perception, beliefs and motion).
add_library(wpca_embedded src/sim_rig.cpp)
add_library(wpca::embedded ALIAS wpca_embedded)
target_compile_features(wpca_embedded PUBLIC cxx_std_20)
target_include_directories(wpca_embedded PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(wpca_embedded
  PUBLIC wpca::core wpca::executor wpca::beliefs wpca::perception wpca::motion wpca::robot_sim
  PRIVATE wpca::robot_frames wpca::sensor wpca::wplang fmt::fmt $<BUILD_INTERFACE:wpca::warnings>)
