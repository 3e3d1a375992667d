# Segmentation: image I/O, the classifier on synthetic cryosections, keyframes, the real VHP frame.
vp_c_test(segment_image_io ${CMAKE_CURRENT_SOURCE_DIR}/test_image_io.c)
# The head phantom: the whole of it, the head slab (3 annotated slices suffice there) and keyframes
# with registration; Dice computed with NumPy.
vp_py_test(segment_classifier_head test_segment_phantom.py whole)
vp_py_test(segment_classifier_slab test_segment_phantom.py slab)
vp_py_test(segment_keyframes_head test_segment_phantom.py keyframes)
# Real anatomy: cryosim stacks of the Colin27 labels, two palettes, keyframes 1/2/5, registration.
vp_py_test(segment_colin27 test_segment_colin27.py)
# long (no sanitizer pass, tests/CMakeLists.txt): the classifier and registration of
# segment_classifier_*, segment_register and segment_stack_input, on the Colin27-sized stacks
set_tests_properties(segment_colin27 PROPERTIES LABELS long)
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
