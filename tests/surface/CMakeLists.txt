# Tests of surface/, the mesh formats in io/ and voxelize/ resampling and mesh voxelization.
vp_c_test(surface_resample ${CMAKE_CURRENT_SOURCE_DIR}/test_surface_resample.c)
vp_c_test(surface_extract ${CMAKE_CURRENT_SOURCE_DIR}/test_surface_extract.c)
vp_c_test(surface_heal ${CMAKE_CURRENT_SOURCE_DIR}/test_surface_heal.c)
vp_py_test(surface_cli test_surface_cli.py)
vp_c_test(surface_decimate ${CMAKE_CURRENT_SOURCE_DIR}/test_surface_decimate.c)
vp_py_test(surface_colin27 test_surface_colin27.py)
vp_c_test(surface_mmdecimate ${CMAKE_CURRENT_SOURCE_DIR}/test_surface_mmdecimate.c)
