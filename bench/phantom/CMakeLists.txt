# Head phantom generation time at 1 and 0.5 mm, .vdb write/read time and size against dense.
add_executable(bench_phantom ${CMAKE_CURRENT_SOURCE_DIR}/bench_phantom.c)
target_link_libraries(bench_phantom PRIVATE voxphantom_internal m)
