# libvp_annot_window.so: the annotate window in OpenCV HighGUI (and Qt behind it) behind
# vp_annot_window_module.h, loaded when the first window opens (core/vp_module.h).
vp_loadable_module(vp_annot_window annot_window window_bridge.cpp)
target_include_directories(vp_annot_window PRIVATE ${CMAKE_SOURCE_DIR}/segment ${CMAKE_SOURCE_DIR}/io
                           ${CMAKE_SOURCE_DIR}/core)
target_link_libraries(vp_annot_window PRIVATE opencv_highgui opencv_imgproc opencv_core)
