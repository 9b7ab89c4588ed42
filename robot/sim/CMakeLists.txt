find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(fmt REQUIRED)
find_package(Threads REQUIRED)

# The default robot: a simulated world, Kinect v2 and differential drive.
add_library(wpca_robot_sim src/world.cpp src/kinect.cpp src/drive.cpp src/free_floor.cpp)
add_library(wpca::robot_sim ALIAS wpca_robot_sim)
target_compile_features(wpca_robot_sim PUBLIC cxx_std_20)
target_include_directories(wpca_robot_sim PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(wpca_robot_sim
  PUBLIC wpca::core wpca::robot_frames wpca::wplang Eigen3::Eigen
  PRIVATE fmt::fmt Threads::Threads $<BUILD_INTERFACE:wpca::warnings>)

# The Kinect's renderer is the simulator's hot loop (bench/README.md, "The
# simulated Kinect alone"): -O3 (unrolling and vectorisation; no change to
# floating-point semantics, so the same bytes) is about 10 % faster there
# than the build type's -O2. Debug builds keep their flags.
set_source_files_properties(src/kinect.cpp PROPERTIES COMPILE_OPTIONS "$<$<NOT:$<CONFIG:Debug>>:-O3>")
