vp_module(vp_fd_solver vp_core vp_io cjson OpenImageIO::OpenImageIO)
