# Surface chain on the 1 mm head phantom (extraction, healing, HC smoothing, decimation to 5000
# triangles per tissue) and the self-intersection check of a 1 M triangle mesh.
add_executable(bench_surface ${CMAKE_CURRENT_SOURCE_DIR}/bench_surface.c)
target_link_libraries(bench_surface PRIVATE voxphantom_internal m)
