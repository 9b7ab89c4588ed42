add_subdirectory(perception)
add_subdirectory(beliefs)
add_subdirectory(sensor)
add_subdirectory(nodes)
