# Tissue dielectric properties (Gabriel 1996) and the FDTD exporters, checked with real readers
# (h5py, the openEMS binary, python3-meep, nibabel, VTK) against a volume with known labels.
vp_c_test(export_dielectric ${CMAKE_CURRENT_SOURCE_DIR}/test_dielectric.c)
vp_c_test(export_materials ${CMAKE_CURRENT_SOURCE_DIR}/test_materials.c)
vp_py_test(export_gabriel_table test_gabriel_table.py)
vp_py_test(export_props_cli test_props_cli.py)

# The test volume writer (not a test itself): OUT.vdb plus its ground truth.
add_executable(export_make_labels ${CMAKE_CURRENT_SOURCE_DIR}/make_labels.c)
target_link_libraries(export_make_labels PRIVATE voxphantom_internal m)
foreach(t openems gprmax meep raw images errors head)
  vp_py_test(export_${t} test_export_${t}.py $<TARGET_FILE:export_make_labels>)
endforeach()
vp_py_test(export_res test_export_res.py)
