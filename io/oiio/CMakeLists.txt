# libvp_image_oiio.so: OpenImageIO behind vp_image_module.h, loaded on first use (core/vp_module.h).
# A MODULE (dlopen only, never linked) in the build tree's modules/ folder, where the program finds
# it while developing, and in lib/voxphantom/ when installed.
add_library(vp_image_oiio MODULE image_bridge.cpp)
set_target_properties(vp_image_oiio PROPERTIES PREFIX "lib" OUTPUT_NAME vp_image_oiio
                      LIBRARY_OUTPUT_DIRECTORY ${VP_MODULE_DIR_BUILD}
                      CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_include_directories(vp_image_oiio PRIVATE ${CMAKE_SOURCE_DIR}/io ${CMAKE_SOURCE_DIR}/core)
target_link_libraries(vp_image_oiio PRIVATE OpenImageIO::OpenImageIO)
# Its only export is image_oiio_v1; an undefined symbol is a link error here, not a load error
# later. (Not under clang's sanitizers, whose runtime only the executable carries.)
if(NOT VP_FUZZ)
  target_link_options(vp_image_oiio PRIVATE "LINKER:--no-undefined")
endif()
install(TARGETS vp_image_oiio LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/voxphantom)
