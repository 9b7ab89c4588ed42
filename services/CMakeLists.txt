add_subdirectory(perception)
add_subdirectory(mapping)  # the floor map (§5.3): the belief store holds one
add_subdirectory(beliefs)
add_subdirectory(sensor)
add_subdirectory(motion)
add_subdirectory(sharing)  # fleet sharing: the executor and the nodes link it
add_subdirectory(executor)
add_subdirectory(embedded)
add_subdirectory(nodes)
add_subdirectory(robot)  # make_robot: the composition root (wpca run, wpca service, tests, benches)
