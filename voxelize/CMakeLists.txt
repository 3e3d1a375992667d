vp_module(vp_voxelize vp_core vp_io OpenVDB::openvdb)
