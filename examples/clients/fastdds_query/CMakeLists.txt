# Fast DDS: the fastddsgen types of wpca::idl and nothing of WPCA's libraries.
add_executable(wpca_query_fastdds wpca_query_fastdds.cpp)
target_link_libraries(wpca_query_fastdds PRIVATE wpca::idl wpca::warnings)
target_compile_definitions(wpca_query_fastdds PRIVATE WPCA_QOS_FILE="${PROJECT_SOURCE_DIR}/config/wpca_qos.xml")
set_target_properties(wpca_query_fastdds PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
