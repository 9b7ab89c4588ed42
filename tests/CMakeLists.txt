add_subdirectory(core)
add_subdirectory(wplang)
add_subdirectory(robot)
add_subdirectory(perception)
