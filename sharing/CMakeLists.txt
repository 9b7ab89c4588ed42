find_package(fmt REQUIRED)

# Fleet sharing (thesis §5.5, DESIGN.md §2): belief-set exchange (chunks,
# reassembly, credit window, validation of foreign beliefs) and world-frame
# matching. No DDS: the services/nodes adapter carries it.
add_library(wpca_sharing src/transfer.cpp)
add_library(wpca::sharing ALIAS wpca_sharing)
target_compile_features(wpca_sharing PUBLIC cxx_std_20)
target_include_directories(wpca_sharing PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(wpca_sharing
  PUBLIC wpca::core wpca::beliefs
  PRIVATE fmt::fmt $<BUILD_INTERFACE:wpca::warnings>)
