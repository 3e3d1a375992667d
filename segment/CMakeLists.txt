vp_module(vp_segment vp_core vp_io ${OpenCV_LIBS} OpenImageIO::OpenImageIO)
