add_subdirectory(wplang)
