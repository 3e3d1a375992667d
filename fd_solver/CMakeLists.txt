vp_module(vp_fd_solver vp_core vp_io cjson)
# The solver kernels' guarded divisions (0 outside the solve) vectorise only when the compiler
# may evaluate them unconditionally; the solver never relies on floating-point traps.
file(GLOB vp_fd_kernels ${CMAKE_CURRENT_SOURCE_DIR}/mg_*.c ${CMAKE_CURRENT_SOURCE_DIR}/cg.c)
set_source_files_properties(${vp_fd_kernels} PROPERTIES COMPILE_OPTIONS "-fno-trapping-math")

# The PETSc backend (--backend petsc, vp_petsc.h): petsc_*.c when pkg-config finds PETSc (Debian's
# petsc-dev installs PETSc.pc, an alternative pointing under /usr/lib/petscdir) and MPI, else
# petsc_none.c, which reports the backend as absent.
option(VP_PETSC "Build the PETSc backend when PETSc is found" ON)
find_package(PkgConfig QUIET)
if(VP_PETSC AND PkgConfig_FOUND)
  pkg_check_modules(PETSC QUIET PETSc)
endif()
find_package(MPI QUIET COMPONENTS C)
get_target_property(vp_fd_srcs vp_fd_solver SOURCES)
list(FILTER vp_fd_srcs EXCLUDE REGEX "/petsc_[^/]*\\.c$")
if(VP_PETSC AND PETSC_FOUND AND MPI_C_FOUND)
  file(GLOB vp_petsc_srcs ${CMAKE_CURRENT_SOURCE_DIR}/petsc_*.c)
  list(FILTER vp_petsc_srcs EXCLUDE REGEX "/petsc_none[^/]*\\.c$")
  # PETSc.pc's Cflags also carry Debian's build flags (-D_FORTIFY_SOURCE=2): only its include
  # folders are taken, and only for the backend's sources
  set_source_files_properties(${vp_petsc_srcs} PROPERTIES INCLUDE_DIRECTORIES "${PETSC_INCLUDE_DIRS}")
  target_link_libraries(vp_fd_solver PUBLIC ${PETSC_LINK_LIBRARIES} MPI::MPI_C)
  message(STATUS "fd_solver: PETSc ${PETSC_VERSION} found, --backend petsc built")
  set(VP_HAVE_PETSC ON CACHE INTERNAL "the PETSc backend is built")
else()
  set(vp_petsc_srcs ${CMAKE_CURRENT_SOURCE_DIR}/petsc_none.c ${CMAKE_CURRENT_SOURCE_DIR}/petsc_none_out.c)
  message(STATUS "fd_solver: PETSc (pkg-config PETSc) or MPI not found, --backend petsc not built")
  set(VP_HAVE_PETSC OFF CACHE INTERNAL "the PETSc backend is built")
endif()
set_target_properties(vp_fd_solver PROPERTIES SOURCES "${vp_fd_srcs};${vp_petsc_srcs}")
