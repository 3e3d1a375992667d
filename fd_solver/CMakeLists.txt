vp_module(vp_fd_solver vp_core vp_io cjson)
# The solver kernels' guarded divisions (0 outside the solve) vectorise only when the compiler
# may evaluate them unconditionally; the solver never relies on floating-point traps.
file(GLOB vp_fd_kernels ${CMAKE_CURRENT_SOURCE_DIR}/mg_*.c ${CMAKE_CURRENT_SOURCE_DIR}/cg.c)
set_source_files_properties(${vp_fd_kernels} PROPERTIES COMPILE_OPTIONS "-fno-trapping-math")

# The PETSc backend (--backend petsc, vp_petsc.h) as the module libvp_petsc.so
# (vp_petsc_module.h): petsc_*.c, built when pkg-config finds PETSc (Debian's petsc-dev installs
# PETSc.pc, an alternative pointing under /usr/lib/petscdir) and MPI. The program holds only
# petsc_load.c, which loads it on vp_petsc_init (or reports the backend as absent), so PETSc, MPI
# and the ~55 libraries behind them load only for `solve --backend petsc`.
option(VP_PETSC "Build the PETSc backend when PETSc is found" ON)
find_package(PkgConfig QUIET)
if(VP_PETSC AND PkgConfig_FOUND)
  pkg_check_modules(PETSC QUIET PETSc)
endif()
find_package(MPI QUIET COMPONENTS C)
get_target_property(vp_fd_srcs vp_fd_solver SOURCES)
list(FILTER vp_fd_srcs EXCLUDE REGEX "/petsc_[^/]*\\.c$")
list(APPEND vp_fd_srcs ${CMAKE_CURRENT_SOURCE_DIR}/petsc_load.c)
set_target_properties(vp_fd_solver PROPERTIES SOURCES "${vp_fd_srcs}")
if(VP_PETSC AND PETSC_FOUND AND MPI_C_FOUND)
  file(GLOB vp_petsc_srcs ${CMAKE_CURRENT_SOURCE_DIR}/petsc_*.c)
  list(FILTER vp_petsc_srcs EXCLUDE REGEX "/petsc_load\\.c$")
  vp_loadable_module(vp_petsc petsc ${vp_petsc_srcs})
  # PETSc.pc's Cflags also carry Debian's build flags (-D_FORTIFY_SOURCE=2): only its include
  # folders are taken
  target_include_directories(vp_petsc PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PETSC_INCLUDE_DIRS}
                             $<TARGET_PROPERTY:vp_core,INTERFACE_INCLUDE_DIRECTORIES>
                             $<TARGET_PROPERTY:vp_io,INTERFACE_INCLUDE_DIRECTORIES>)
  # hdf5: PETSc's petscviewerhdf5.h (petsc_output.c, --fields-format hdf5) includes hdf5.h
  target_link_libraries(vp_petsc PRIVATE ${PETSC_LINK_LIBRARIES} MPI::MPI_C OpenMP::OpenMP_C hdf5::hdf5 m)
  set_source_files_properties(petsc_load.c PROPERTIES COMPILE_DEFINITIONS VP_HAVE_PETSC=1)
  message(STATUS "fd_solver: PETSc ${PETSC_VERSION} found, --backend petsc built (libvp_petsc.so)")
  set(VP_HAVE_PETSC ON CACHE INTERNAL "the PETSc backend is built")
else()
  message(STATUS "fd_solver: PETSc (pkg-config PETSc) or MPI not found, --backend petsc not built")
  set(VP_HAVE_PETSC OFF CACHE INTERNAL "the PETSc backend is built")
endif()
