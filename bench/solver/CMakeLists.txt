# bench_bandwidth: STREAM triad and the bytes per multigrid level against it (no dependency).
add_executable(bench_bandwidth bench_bandwidth.c bench_model.c)
target_link_libraries(bench_bandwidth PRIVATE voxphantom_lib OpenMP::OpenMP_C m)
# bench_sweep_layout: the smoother's sweep in the solver's row layout against split colours.
add_executable(bench_sweep_layout bench_sweep_layout.c)
target_link_libraries(bench_sweep_layout PRIVATE OpenMP::OpenMP_C m)
# bench_solver: our multigrid-PCG against hypre's PFMG-PCG on the identical system (see run.sh).
find_package(MPI COMPONENTS C)
find_library(VP_HYPRE_LIB HYPRE)
find_path(VP_HYPRE_INCLUDE HYPRE_struct_ls.h PATH_SUFFIXES hypre)
if(MPI_C_FOUND AND VP_HYPRE_LIB AND VP_HYPRE_INCLUDE)
  add_executable(bench_solver bench_solver.c bench_model.c)
  target_include_directories(bench_solver PRIVATE ${VP_HYPRE_INCLUDE})
  target_link_libraries(bench_solver PRIVATE voxphantom_internal ${VP_HYPRE_LIB} MPI::MPI_C OpenMP::OpenMP_C m)
else()
  message(STATUS "bench/solver: hypre or MPI not found, bench_solver not built")
endif()
