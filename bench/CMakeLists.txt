# Benchmarks: one folder per stage (bench/NAME/CMakeLists.txt); each prints its figures, with
# ratios against a peer measured in the same run. Run them with `make bench`.
file(GLOB vp_bench_dirs LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(d ${vp_bench_dirs})
  if(IS_DIRECTORY ${d} AND EXISTS ${d}/CMakeLists.txt)
    add_subdirectory(${d})
  endif()
endforeach()
