# Mesh level sets: ours (voxelize/mesh_sdf.c) against OpenVDB's meshToUnsignedDistanceField on the
# same grid, cost and distances against a brute-force oracle (docs/surface.md, "Level sets").
add_executable(bench_mesh_sdf ${CMAKE_CURRENT_SOURCE_DIR}/bench_mesh_sdf.c ${CMAKE_CURRENT_SOURCE_DIR}/udf_bridge.cpp)
target_link_libraries(bench_mesh_sdf PRIVATE voxphantom_internal OpenVDB::openvdb m)
