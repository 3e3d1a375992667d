# File formats: OpenVDB and OpenImageIO (behind the *_bridge.cpp files, so private: their headers
# and flags reach no other module), NIfTI/Analyze (libnifti), MetaImage, VTI, TSV tissue tables, HDF5.
vp_module(vp_io vp_core vp_nifti ZLIB::ZLIB cjson hdf5::hdf5)
target_link_libraries(vp_io PRIVATE OpenVDB::openvdb OpenImageIO::OpenImageIO ${VP_DEFLATE_LIB})
target_include_directories(vp_io PRIVATE ${VP_DEFLATE_INCLUDE})
if(VP_FUZZ)
  # OpenVDB 10.0's RootNode::readTopology (a header template, so compiled here) loads a byte of
  # a corrupt file as a bool: UB in the library that stopped the vdb target within seconds and
  # would make CI's 20 s run fail by chance. Every other check stays on.
  set_source_files_properties(vdb_bridge.cpp PROPERTIES COMPILE_OPTIONS "-fno-sanitize=bool")
endif()
