# Built-in phantoms: analytic sphere volumes, head phantom anatomy at 1 and 2 mm, the command;
# voxelized meshes with their level sets.
vp_c_test(phantom_sphere ${CMAKE_CURRENT_SOURCE_DIR}/test_phantom_sphere.c)
vp_c_test(phantom_head ${CMAKE_CURRENT_SOURCE_DIR}/test_phantom_head.c)
vp_py_test(phantom_cli test_phantom_cli.py)
vp_py_test(phantom_muscle test_phantom_muscle.py)
# Resampling through the sub-voxel geometry against the phantom made natively on the same grid.
vp_c_test(resample_geometry ${CMAKE_CURRENT_SOURCE_DIR}/test_resample_geometry.c)
vp_py_test(resample_cli test_resample_cli.py)
# voxelize --mesh's level sets: icospheres against their analytic distances, Colin27's signs
vp_c_test(voxelize_levelset ${CMAKE_CURRENT_SOURCE_DIR}/test_voxelize_levelset.c)
