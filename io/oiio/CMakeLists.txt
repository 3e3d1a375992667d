# libvp_image_oiio.so: OpenImageIO behind vp_image_module.h, loaded on first use (core/vp_module.h).
vp_loadable_module(vp_image_oiio image_oiio image_bridge.cpp)
target_include_directories(vp_image_oiio PRIVATE ${CMAKE_SOURCE_DIR}/io ${CMAKE_SOURCE_DIR}/core)
target_link_libraries(vp_image_oiio PRIVATE OpenImageIO::OpenImageIO)
