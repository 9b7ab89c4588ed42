add_subdirectory(wpca)
