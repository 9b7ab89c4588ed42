# Built only with -DWPCA_FUZZ=ON and clang (see .ci/run).
add_executable(wplang_fuzz wplang_fuzz.cpp)
target_link_libraries(wplang_fuzz PRIVATE wpca::wplang)
target_compile_options(wplang_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_options(wplang_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
