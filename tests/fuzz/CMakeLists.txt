# Built only with -DWPCA_FUZZ=ON and clang (see scripts/test.sh).
function(wpca_fuzz_target name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE ${ARGN})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
endfunction()

wpca_fuzz_target(wplang_fuzz wpca::wplang)
wpca_fuzz_target(recording_fuzz wpca::robot_frames)   # frames.json + PNG headers
wpca_fuzz_target(world_fuzz wpca::robot_sim)          # world files through the simulator
wpca_fuzz_target(robot_fuzz wpca::robot_frames wpca::robot_pose)  # robot files through pose evaluation
# Samples from DDS peers: CDR bytes through the wire conversions into the store.
wpca_fuzz_target(wire_fuzz wpca::nodes wpca::beliefs wpca::idl)
target_include_directories(wire_fuzz PRIVATE ${PROJECT_SOURCE_DIR}/services/nodes/src)
