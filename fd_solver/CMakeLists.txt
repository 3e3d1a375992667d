vp_module(vp_fd_solver vp_core vp_io cjson OpenImageIO::OpenImageIO)
# The solver kernels' guarded divisions (0 outside the solve) vectorise only when the compiler
# may evaluate them unconditionally; the solver never relies on floating-point traps.
file(GLOB vp_fd_kernels ${CMAKE_CURRENT_SOURCE_DIR}/mg_*.c ${CMAKE_CURRENT_SOURCE_DIR}/cg.c)
set_source_files_properties(${vp_fd_kernels} PROPERTIES COMPILE_OPTIONS "-fno-trapping-math")
