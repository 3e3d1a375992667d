# io: label, field and table formats, checked by round trips and by real readers from Debian
# (nibabel, vdb_print, pyopenvdb, VTK).
vp_c_test(io_roundtrip ${CMAKE_CURRENT_SOURCE_DIR}/test_io_roundtrip.c)
vp_c_test(io_vdb_stream ${CMAKE_CURRENT_SOURCE_DIR}/test_io_vdb_stream.c)
vp_c_test(io_vdb_box ${CMAKE_CURRENT_SOURCE_DIR}/test_io_vdb_box.c)
vp_c_test(io_vdb_scan ${CMAKE_CURRENT_SOURCE_DIR}/test_io_vdb_scan.c)
vp_c_test(io_tsv ${CMAKE_CURRENT_SOURCE_DIR}/test_io_tsv.c)
vp_c_test(io_fuzz_crashes ${CMAKE_CURRENT_SOURCE_DIR}/test_io_fuzz_crashes.c)

# Writes the fields that test_io_fields.py reads back with pyopenvdb and nibabel.
add_executable(io_fields_writer ${CMAKE_CURRENT_SOURCE_DIR}/io_fields_writer.c)
target_link_libraries(io_fields_writer PRIVATE voxphantom_internal vp_test_util m)
vp_py_test(io_fields test_io_fields.py $<TARGET_FILE:io_fields_writer>)

vp_py_test(io_nibabel test_io_nibabel.py)
vp_py_test(io_vdb_print test_io_vdb_print.py)
vp_py_test(io_vtk test_io_vtk.py)
vp_py_test(io_colin27 test_io_colin27.py)
vp_py_test(io_bad_input test_io_bad_input.py)
vp_py_test(io_tables test_io_tables.py)
vp_py_test(io_vptest_skips test_vptest_skips.py)
vp_py_test(io_error_messages test_io_error_messages.py)
vp_py_test(io_vdb_shells test_io_vdb_shells.py)

# The OpenVDB-only reader (no voxphantom code) against nibabel: every voxel of every .vdb label grid.
add_executable(vdb_labels_dump ${CMAKE_CURRENT_SOURCE_DIR}/vdb_labels_dump_bridge.cpp)
target_link_libraries(vdb_labels_dump PRIVATE OpenVDB::openvdb)
vp_py_test(io_vdb_oracle test_io_vdb_oracle.py $<TARGET_FILE:vdb_labels_dump>)
