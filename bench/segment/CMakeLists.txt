# Segmentation throughput: synthetic 2048 x 1216 frames through classifier + clean-up, streamed to .vdb.
add_executable(bench_segment ${CMAKE_CURRENT_SOURCE_DIR}/bench_segment.c)
target_link_libraries(bench_segment PRIVATE voxphantom_internal m)
