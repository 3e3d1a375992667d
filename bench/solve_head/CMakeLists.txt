# region_bias: the head phantom's region averages (Eq. 5.1) per voxel class and J formula, and
# the region volumes (run.sh prints the convergence table; region_bias says where it comes from).
add_executable(region_bias region_bias.c)
target_link_libraries(region_bias PRIVATE voxphantom_lib OpenMP::OpenMP_C m)
