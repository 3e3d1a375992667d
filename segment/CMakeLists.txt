# Segmentation: colour cryosection stacks to label volumes (OpenCV behind *_bridge.cpp), the
# cryosection simulator and the scores. OpenMP runs slices in parallel; cJSON reads configs.
vp_module(vp_segment vp_core vp_io ${OpenCV_LIBS} OpenMP::OpenMP_C OpenMP::OpenMP_CXX cjson)
