# Segmentation: image I/O, the classifier on synthetic cryosections, keyframes, the real VHP frame.
vp_c_test(segment_image_io ${CMAKE_CURRENT_SOURCE_DIR}/test_image_io.c)
vp_c_test(segment_classifier_head ${CMAKE_CURRENT_SOURCE_DIR}/test_classifier_head.c)
vp_c_test(segment_keyframes_head ${CMAKE_CURRENT_SOURCE_DIR}/test_classifier_head.c)
target_compile_definitions(segment_keyframes_head PRIVATE SEG_KEYFRAMES=1)
vp_c_test(segment_vhp_frame ${CMAKE_CURRENT_SOURCE_DIR}/test_vhp_frame.c)
vp_c_test(segment_seg2d ${CMAKE_CURRENT_SOURCE_DIR}/test_seg2d.c)
vp_c_test(segment_stack_input ${CMAKE_CURRENT_SOURCE_DIR}/test_stack_input.c)
