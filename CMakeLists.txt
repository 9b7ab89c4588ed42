cmake_minimum_required(VERSION 3.23)
# C is enabled too: PCL 1.13's VTK config needs it (later issues).
project(wpca VERSION 0.1.0 LANGUAGES C CXX)

option(WPCA_DEVELOPER_MODE "Build tests, examples and benchmarks" ON)
option(WPCA_FUZZ "Build only the libFuzzer targets (needs clang)" OFF)
option(WPCA_BENCH "Build benchmarks" ON)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "" FORCE)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
  set(CMAKE_C_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

# Warnings for the project's own code; generated sources opt out per file.
add_library(wpca_warnings INTERFACE)
target_compile_options(wpca_warnings INTERFACE -Wall -Wextra -Werror)
add_library(wpca::warnings ALIAS wpca_warnings)

if(WPCA_FUZZ)
  # The front end, the robot's readers (recordings, worlds, poses) and the
  # wire conversions and belief store are instrumented; only the fuzz targets
  # and the libraries they need are built.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
  add_subdirectory(core)
  add_subdirectory(wplang)
  add_subdirectory(robot)
  add_subdirectory(idl)
  add_subdirectory(services)
  add_subdirectory(security)  # the nodes link it (--security)
  add_subdirectory(tests/fuzz)
  return()
endif()

add_subdirectory(core)
add_subdirectory(wplang)
add_subdirectory(idl)
add_subdirectory(services)
add_subdirectory(robot)
add_subdirectory(security)
add_subdirectory(apps)

if(WPCA_DEVELOPER_MODE AND NOT WPCA_FUZZ)
  enable_testing()
  add_subdirectory(tests)
  add_subdirectory(examples)
  if(WPCA_BENCH)
    add_subdirectory(bench)
  endif()
endif()
