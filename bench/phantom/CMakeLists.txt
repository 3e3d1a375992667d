# Head phantom generation time at 1 and 0.5 mm, .vdb write/read time and size against dense.
add_executable(bench_phantom ${CMAKE_CURRENT_SOURCE_DIR}/bench_phantom.c)
target_link_libraries(bench_phantom PRIVATE voxphantom_internal m)
# The same phantom read back by boxes of z slices (the PETSc ranks' read), never whole.
add_executable(bench_vdb_slabs ${CMAKE_CURRENT_SOURCE_DIR}/bench_vdb_slabs.c)
target_link_libraries(bench_vdb_slabs PRIVATE voxphantom_internal)
