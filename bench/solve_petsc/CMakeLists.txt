# The PETSc backend against the native solver (run.sh): it runs the `voxphantom` command under
# mpirun. The placement's summaries from one streamed pass over a .vdb (run.sh's `placement`).
add_executable(bench_labels_scan ${CMAKE_CURRENT_SOURCE_DIR}/bench_labels_scan.c)
target_link_libraries(bench_labels_scan PRIVATE voxphantom_internal)
