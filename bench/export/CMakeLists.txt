# FDTD exports of the 2 mm head phantom: seconds per format against a raw-write peer.
add_executable(bench_export ${CMAKE_CURRENT_SOURCE_DIR}/bench_export.c)
target_link_libraries(bench_export PRIVATE voxphantom_internal m)
