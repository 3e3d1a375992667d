# Segmentation: colour cryosection stacks to label volumes, the cryosection simulator and the
# scores. OpenMP runs slices in parallel; cJSON reads configs. What uses OpenCV's core and imgproc
# (cv/*_bridge.cpp) is a module, cv/, loaded on the first call (segment_cv_load.c); the annotate
# window (HighGUI, and Qt behind it) is another, highgui/, loaded only when a window opens.
vp_module(vp_segment vp_core vp_io OpenMP::OpenMP_C OpenMP::OpenMP_CXX cjson)
add_subdirectory(cv)
add_subdirectory(highgui)
