find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(fmt REQUIRED)

# What every other folder may use (DESIGN §2): errors (Error, Expected),
# units, small Eigen geometry value types and the WP shape values of a frame (wp_set.hpp). Depends on nothing of ours.
add_library(wpca_core src/error.cpp src/units.cpp src/paths.cpp src/wp_set.cpp)
add_library(wpca::core ALIAS wpca_core)
target_compile_features(wpca_core PUBLIC cxx_std_20)
target_include_directories(wpca_core PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(wpca_core
  PUBLIC Eigen3::Eigen
  PRIVATE fmt::fmt $<BUILD_INTERFACE:wpca::warnings>)
