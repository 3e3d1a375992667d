# libvp_segment_cv.so: every file that uses OpenCV's core and imgproc (the per-slice operators,
# the classifier, the registration's phase correlation, the annotate picture) behind
# vp_segment_cv_module.h, loaded on first use by segment/segment_cv_load.c (core/vp_module.h).
vp_loadable_module(vp_segment_cv segment_cv segment_cv_module.c annotate_bridge.cpp classifier_bridge.cpp
                   interpolate_bridge.cpp register_bridge.cpp seg2d_bridge.cpp)
target_include_directories(vp_segment_cv PRIVATE ${CMAKE_SOURCE_DIR}/segment ${CMAKE_SOURCE_DIR}/io
                           ${CMAKE_SOURCE_DIR}/core ${CMAKE_SOURCE_DIR}/surface ${CMAKE_SOURCE_DIR}/voxelize)
target_link_libraries(vp_segment_cv PRIVATE opencv_imgproc opencv_core m)
