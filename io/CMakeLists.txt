# File formats: OpenVDB (behind vdb_bridge.cpp and vdb_labels_read_bridge.cpp, so private: its
# headers and flags reach no other module), NIfTI/Analyze (libnifti), MetaImage, VTI, TSV tissue
# tables; HDF5 (openEMS, gprMax, MEEP, leadfields) and PNG/JPEG/TIFF through OpenImageIO in modules
# loaded on first use (h5/, oiio/), PNG writing through libpng (png_write.c).
vp_module(vp_io vp_core vp_nifti ZLIB::ZLIB cjson)
target_link_libraries(vp_io PRIVATE OpenVDB::openvdb ${VP_DEFLATE_LIB} PNG::PNG)
target_include_directories(vp_io PRIVATE ${VP_DEFLATE_INCLUDE})
add_subdirectory(oiio)
add_subdirectory(h5)
if(VP_FUZZ)
  # OpenVDB 10.0's RootNode::readTopology (a header template, so compiled here) loads a byte of
  # a corrupt file as a bool: UB in the library that stopped the vdb target within seconds and
  # would make CI's 20 s run fail by chance. Every other check stays on.
  set_source_files_properties(vdb_bridge.cpp vdb_labels_read_bridge.cpp PROPERTIES COMPILE_OPTIONS "-fno-sanitize=bool")
endif()
