# File formats: OpenVDB and OpenImageIO (behind the *_bridge.cpp files, so private: their headers
# and flags reach no other module), NIfTI/Analyze (libnifti), MetaImage, VTI, TSV tissue tables, HDF5.
vp_module(vp_io vp_core vp_nifti ZLIB::ZLIB cjson hdf5::hdf5)
target_link_libraries(vp_io PRIVATE OpenVDB::openvdb OpenImageIO::OpenImageIO)
