add_subdirectory(wplang)
add_subdirectory(robot)
add_subdirectory(perception)
