find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(fmt REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc)

# Fleet knowledge sharing (thesis §5.5, DESIGN.md §2), no DDS (the
# services/nodes adapter carries it):
#   transfer.cpp  belief-set exchange: chunks, reassembly, credit window,
#                 validation of foreign beliefs;
#   matching.cpp  world-frame matching (§5.5.1, scenario 1): corner patches of
#                 registered RGB and their 2D correlation (Eq. 5.6).
# OpenCV stays PRIVATE: matching.hpp includes none of it.
add_library(wpca_sharing src/transfer.cpp src/matching.cpp)
add_library(wpca::sharing ALIAS wpca_sharing)
target_compile_features(wpca_sharing PUBLIC cxx_std_20)
target_include_directories(wpca_sharing PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(wpca_sharing
  PUBLIC wpca::core wpca::beliefs Eigen3::Eigen
  PRIVATE opencv_core opencv_imgproc fmt::fmt $<BUILD_INTERFACE:wpca::warnings>)
