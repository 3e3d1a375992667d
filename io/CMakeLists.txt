# File formats: OpenVDB (bridge), NIfTI/Analyze (libnifti), MetaImage, VTI, TSV tissue tables, HDF5.
vp_module(vp_io vp_core OpenVDB::openvdb vp_nifti ZLIB::ZLIB cjson OpenImageIO::OpenImageIO hdf5::hdf5)
