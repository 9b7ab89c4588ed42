# example plan files are compiled by the main job (README)
add_subdirectory(clients)
