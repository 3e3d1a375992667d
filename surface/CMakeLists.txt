vp_module(vp_surface vp_core vp_io OpenVDB::openvdb)
