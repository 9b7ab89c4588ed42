add_subdirectory(pose)
add_subdirectory(frames)
add_subdirectory(sim)
