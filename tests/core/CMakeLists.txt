vp_c_test(test_core ${CMAKE_CURRENT_SOURCE_DIR}/test_core.c)
vp_c_test(core_union_find ${CMAKE_CURRENT_SOURCE_DIR}/test_union_find.c)
vp_c_test(core_outdir ${CMAKE_CURRENT_SOURCE_DIR}/test_outdir.c)
