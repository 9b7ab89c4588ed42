find_package(fmt REQUIRED)

# The plan executor (thesis §3.6.2, §3.6.6-§3.6.7): the BDI cycle over the
# typed plan IR, with every standard skill bound. No DDS: Ports carries the
# cycles (services/nodes: over DDS; services/embedded: in process).
add_library(wpca_executor src/executor.cpp src/skills.cpp src/floor_mapping.cpp)
add_library(wpca::executor ALIAS wpca_executor)
target_compile_features(wpca_executor PUBLIC cxx_std_20)
target_include_directories(wpca_executor PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(wpca_executor
  PUBLIC wpca::core wpca::wplang wpca::beliefs wpca::sharing
  PRIVATE fmt::fmt $<BUILD_INTERFACE:wpca::warnings>)
