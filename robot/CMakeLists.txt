add_subdirectory(frames)
add_subdirectory(sim)
