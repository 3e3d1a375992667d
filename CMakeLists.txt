# voxphantom: anatomy to numbers. One library per pipeline stage (OBJECT libraries), all linked
# into the shared libvoxphantom and the `voxphantom` command.
cmake_minimum_required(VERSION 3.25)
project(voxphantom VERSION 0.1.0 LANGUAGES C CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
option(VP_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(VP_BUILD_BENCH "Build the benchmarks in bench/" ON)
# libFuzzer build (clang only; `make fuzz`): every file gets coverage instrumentation and ASan+UBSan,
# tests/ holds only the fuzz targets of tests/fuzz/.
option(VP_FUZZ "Build the libFuzzer targets in tests/fuzz/ (needs clang)" OFF)

# Several build trees of one checkout (developers, sanitizer builds) share compiled objects.
find_program(VP_CCACHE ccache)
if(VP_CCACHE)
  set(CMAKE_C_COMPILER_LAUNCHER ${VP_CCACHE})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${VP_CCACHE})
endif()

set(CMAKE_C_STANDARD 17)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

# Our C is warning-free; the C++ bridges include third-party headers we do not control.
add_compile_options(-Wall -Wextra "$<$<COMPILE_LANGUAGE:C>:-Werror>")
add_compile_definitions(_GNU_SOURCE)
if(VP_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(VP_FUZZ)
  if(NOT CMAKE_C_COMPILER_ID STREQUAL "Clang" OR NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "VP_FUZZ needs clang: -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++")
  endif()
  # -Wno-error: gcc's build is the warning gate; clang under instrumentation adds its own remarks
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer -g
                      -Wno-error)
  add_link_options(-fsanitize=address,undefined)
endif()

list(APPEND CMAKE_MODULE_PATH /usr/lib/x86_64-linux-gnu/cmake/OpenVDB)
find_package(OpenMP REQUIRED COMPONENTS C CXX)
find_package(OpenVDB REQUIRED)
find_package(OpenImageIO REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc ml highgui) # highgui: the `annotate` window (a module)
# Debian's NIFTIConfig.cmake points at /usr/lib/libznz.so.3.0.0, which does not exist: find the
# nifti1_io library and header directly.
find_library(VP_NIFTIIO_LIB niftiio REQUIRED)
find_library(VP_ZNZ_LIB znz REQUIRED)
find_path(VP_NIFTI_INCLUDE nifti1_io.h PATH_SUFFIXES nifti REQUIRED)
add_library(vp_nifti INTERFACE)
target_link_libraries(vp_nifti INTERFACE ${VP_NIFTIIO_LIB} ${VP_ZNZ_LIB} ZLIB::ZLIB m)
target_include_directories(vp_nifti INTERFACE ${VP_NIFTI_INCLUDE})
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(cJSON REQUIRED)
find_package(ZLIB REQUIRED)
find_package(PNG REQUIRED) # PNG figures without the OpenImageIO module (io/png_write.c)
# libdeflate (no CMake config in Debian 12's 1.14): the gzip members of the streamed field files
find_library(VP_DEFLATE_LIB deflate REQUIRED)
find_path(VP_DEFLATE_INCLUDE libdeflate.h REQUIRED)

# Helper: one OBJECT library per module from its *.c and *_bridge.cpp files.
# A module with no sources yet is skipped, so stages can land one after another.
function(vp_module name)
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c ${CMAKE_CURRENT_SOURCE_DIR}/*_bridge.cpp)
  if(NOT srcs)
    return()
  endif()
  set_property(GLOBAL APPEND PROPERTY VP_MODULES ${name})
  add_library(${name} OBJECT ${srcs})
  # Only what the public headers declare VP_API (core/vp_api.h) leaves libvoxphantom.so. The C++
  # bridges keep the default: OpenVDB's header templates must stay one copy per program (hidden
  # copies in the command crash openvdb::initialize); the version script keeps them inside the
  # shared library all the same.
  set_target_properties(${name} PROPERTIES C_VISIBILITY_PRESET hidden)
  target_include_directories(${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${name} PUBLIC ${ARGN})
endfunction()

# Before the modules: core/ compiles the installed data folder in (CMAKE_INSTALL_FULL_DATADIR).
include(GNUInstallDirs)
# Modules loaded on first use (core/vp_module.h) go here in the build tree.
set(VP_MODULE_DIR_BUILD ${CMAKE_BINARY_DIR}/modules)

# Helper: TARGET, the module libvp_NAME.so loaded on first use (core/vp_module.h) from SOURCES.
# A MODULE (dlopen only, never linked) in the build tree's modules/ folder, where the programs of
# the build tree find it, and in LIBDIR/voxphantom/ when installed; built with whatever links
# libvoxphantom or the archive. Only NAME_v1 leaves it (a version script: a module may define
# functions of ours, vp_petsc_module.h), and an undefined symbol is a link error here, not a
# load error later (not under clang's sanitizers, whose runtime only the executable carries).
function(vp_loadable_module target name)
  add_library(${target} MODULE ${ARGN})
  set_target_properties(${target} PROPERTIES PREFIX "lib" OUTPUT_NAME vp_${name}
                        LIBRARY_OUTPUT_DIRECTORY ${VP_MODULE_DIR_BUILD}
                        C_VISIBILITY_PRESET hidden CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
  set(map ${CMAKE_BINARY_DIR}/CMakeFiles/vp_${name}.map)
  file(WRITE ${map} "{ global: ${name}_v1; local: *; };\n")
  target_link_options(${target} PRIVATE "LINKER:--version-script=${map}")
  if(NOT VP_FUZZ)
    target_link_options(${target} PRIVATE "LINKER:--no-undefined")
  endif()
  install(TARGETS ${target} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/voxphantom)
  set_property(GLOBAL APPEND PROPERTY VP_LOADABLE_MODULES ${target})
endfunction()
add_subdirectory(core)
add_subdirectory(io)
add_subdirectory(voxelize)
add_subdirectory(segment)
add_subdirectory(surface)
add_subdirectory(fd_solver)

get_property(VP_MODULES GLOBAL PROPERTY VP_MODULES)
add_library(voxphantom_lib SHARED)
set_target_properties(voxphantom_lib PROPERTIES OUTPUT_NAME voxphantom VERSION ${PROJECT_VERSION}
                                                SOVERSION ${PROJECT_VERSION_MAJOR})
# Hidden visibility (vp_module) decides which of our functions leave the library; the version
# script also keeps the C++ template code of the bridges and OpenMP's symbols out of it.
set(VP_EXPORT_MAP ${CMAKE_SOURCE_DIR}/scripts/libvoxphantom.map)
target_link_options(voxphantom_lib PRIVATE "LINKER:--version-script=${VP_EXPORT_MAP}")
set_target_properties(voxphantom_lib PROPERTIES LINK_DEPENDS ${VP_EXPORT_MAP})
# The same objects in a static archive for the programs of this tree (the command, tests,
# benchmarks), which also call functions the shared library keeps hidden. Linking an OBJECT
# library directly puts its objects into the library (once); consumers get only its include
# directories and dependencies.
add_library(voxphantom_internal STATIC)
foreach(m ${VP_MODULES})
  target_link_libraries(voxphantom_lib PUBLIC $<BUILD_INTERFACE:${m}>)
  target_link_libraries(voxphantom_internal PUBLIC ${m})
endforeach()
# Whatever links either library may load the modules: they are built with it.
get_property(VP_LOADABLE_MODULES GLOBAL PROPERTY VP_LOADABLE_MODULES)
add_dependencies(voxphantom_lib ${VP_LOADABLE_MODULES})
add_dependencies(voxphantom_internal ${VP_LOADABLE_MODULES})
# The bridges are C++: programs linking the archive link the C++ runtime too.
set_target_properties(voxphantom_internal PROPERTIES LINKER_LANGUAGE CXX)
target_link_libraries(voxphantom_internal PUBLIC stdc++)

add_subdirectory(cli)

include(CTest)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
if(VP_BUILD_BENCH)
  add_subdirectory(bench)
endif()

# Install: the command, the library, the headers and a pkg-config file. The installed command
# finds libvoxphantom beside it ($ORIGIN/../lib), so any --prefix works without ldconfig.
install(TARGETS voxphantom voxphantom_lib
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
# The public API: these headers, whose functions are declared VP_API, and nothing else. Left out:
# the solver's internals (vp_mg.h, vp_face_geom.h), the format back ends behind vp_labels_io.h
# (vp_vdb.h, vp_labels_nifti.h, vp_labels_simple.h, vp_labels_meta.h, vp_nifti_common.h, which
# includes nifti1_io.h), the cJSON records (vp_montage_json.h, vp_solve_json.h) and the inline
# helpers of our own loops (vp_vec3.h, vp_union_find.h, vp_outdir.h).
set(VP_PUBLIC_HEADERS
    core/vp_api.h core/vp_atomic.h core/vp_data.h core/vp_dielectric.h core/vp_error.h core/vp_geometry.h
    core/vp_grid.h core/vp_labels.h core/vp_levelset.h core/vp_log.h core/vp_memory.h core/vp_mesh.h
    core/vp_tissue.h core/vp_units.h
    io/vp_export.h io/vp_fields_io.h io/vp_image_io.h io/vp_label_sidecars.h io/vp_labels_info.h
    io/vp_labels_io.h io/vp_leadfield_io.h io/vp_mesh_io.h io/vp_outset.h
    voxelize/vp_phantom.h voxelize/vp_resample.h voxelize/vp_topology.h voxelize/vp_voxelize.h
    segment/vp_annotate.h segment/vp_classifier.h segment/vp_cleanup3d.h segment/vp_cryosim.h
    segment/vp_polygons.h segment/vp_polygons_write.h segment/vp_register.h segment/vp_seg2d.h
    segment/vp_segment.h segment/vp_stack.h
    surface/vp_surface.h
    fd_solver/vp_electrode.h fd_solver/vp_fd_system.h fd_solver/vp_head.h fd_solver/vp_positions.h
    fd_solver/vp_regions.h fd_solver/vp_solve.h fd_solver/vp_sweep.h fd_solver/vp_leadfield.h)
list(TRANSFORM VP_PUBLIC_HEADERS PREPEND ${CMAKE_SOURCE_DIR}/)
install(FILES ${VP_PUBLIC_HEADERS} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/voxphantom)
install(DIRECTORY ${CMAKE_SOURCE_DIR}/data/ DESTINATION ${CMAKE_INSTALL_DATADIR}/voxphantom)
configure_file(${CMAKE_SOURCE_DIR}/scripts/voxphantom.pc.in ${CMAKE_BINARY_DIR}/voxphantom.pc @ONLY)
install(FILES ${CMAKE_BINARY_DIR}/voxphantom.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
