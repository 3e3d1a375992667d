vp_c_test(test_core ${CMAKE_CURRENT_SOURCE_DIR}/test_core.c)
