vp_module(vp_core m OpenMP::OpenMP_C ${CMAKE_DL_LIBS})
# Shipped data (tissue tables): the source tree's data/ while developing, the installed copy after
# `cmake --install`; VP_DATA_DIR in the environment overrides both.
target_compile_definitions(vp_core PRIVATE VP_DATA_DIR_BUILD="${CMAKE_SOURCE_DIR}/data"
  VP_DATA_DIR_INSTALL="${CMAKE_INSTALL_FULL_DATADIR}/voxphantom")
# Optional modules (vp_module.h): the build tree's folder is the last place searched.
target_compile_definitions(vp_core PRIVATE VP_MODULE_DIR_BUILD="${VP_MODULE_DIR_BUILD}"
  VP_BUILD_ROOT="${CMAKE_BINARY_DIR}" VP_INSTALL_LIBDIR="${CMAKE_INSTALL_LIBDIR}")
