# Segmentation: image I/O, the classifier on synthetic cryosections, keyframes, the real VHP frame.
vp_c_test(segment_image_io ${CMAKE_CURRENT_SOURCE_DIR}/test_image_io.c)
vp_c_test(segment_classifier_head ${CMAKE_CURRENT_SOURCE_DIR}/test_classifier_head.c)
# The issue's letter on the head slab (skull base to vertex): 3 annotated slices show every tissue.
vp_c_test(segment_classifier_slab ${CMAKE_CURRENT_SOURCE_DIR}/test_classifier_head.c)
target_compile_definitions(segment_classifier_slab PRIVATE SEG_SLAB=150)
vp_c_test(segment_keyframes_head ${CMAKE_CURRENT_SOURCE_DIR}/test_classifier_head.c)
target_compile_definitions(segment_keyframes_head PRIVATE SEG_KEYFRAMES=1)
vp_c_test(segment_vhp_frame ${CMAKE_CURRENT_SOURCE_DIR}/test_vhp_frame.c)
vp_c_test(segment_seg2d ${CMAKE_CURRENT_SOURCE_DIR}/test_seg2d.c)
vp_c_test(segment_stack_input ${CMAKE_CURRENT_SOURCE_DIR}/test_stack_input.c)
vp_c_test(segment_classifier ${CMAKE_CURRENT_SOURCE_DIR}/test_classifier.c)
vp_c_test(segment_cleanup3d ${CMAKE_CURRENT_SOURCE_DIR}/test_cleanup3d.c)
vp_c_test(segment_register ${CMAKE_CURRENT_SOURCE_DIR}/test_register.c)
vp_c_test(segment_annotate ${CMAKE_CURRENT_SOURCE_DIR}/test_annotate.c)
vp_py_test(segment_annotate_gui test_annotate_gui.py)
# vp_seg_evaluate (the acceptance tests' Dice) against planted overlaps and NumPy's scores.
vp_py_test(segment_eval test_segment_eval.py)
