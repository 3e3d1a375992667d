# Segmentation: colour cryosection stacks to label volumes (OpenCV's core, imgproc and ml behind
# *_bridge.cpp), the cryosection simulator and the scores. OpenMP runs slices in parallel; cJSON
# reads configs. The annotate window (HighGUI, and Qt behind it) is a module of its own, highgui/,
# loaded only when a window opens.
vp_module(vp_segment vp_core vp_io opencv_core opencv_imgproc opencv_ml OpenMP::OpenMP_C OpenMP::OpenMP_CXX cjson)
add_subdirectory(highgui)
