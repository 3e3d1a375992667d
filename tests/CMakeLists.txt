# ctest suites. C tests assert values through tests/vp_test.h; Python tests drive the real readers
# of Debian (nibabel, h5py, VTK, ...) through tests/vptest.py. A test exits 77 to skip (for example
# when ../shared/data is absent), with a message saying why.
find_program(VP_PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH REQUIRED)
set(VP_SHARED_DATA ${CMAKE_SOURCE_DIR}/../shared/data)

add_library(vp_test_util INTERFACE)
target_include_directories(vp_test_util INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})

# Sanitizer builds: suppress the known third-party leaks (sanitizer/lsan.supp). The stack of every
# allocation is taken by the fast frame-pointer unwinder, except in the tests below, whose leak
# lies under a third-party function that only the full unwinder sees (it makes every malloc about
# twice as slow: the whole suite's time).
#   segment_image_io: OpenImageIO's PNG read callback on a truncated file (a C++ frame of a
#   library built without frame pointers)
set(VP_SLOW_UNWIND_TESTS segment_image_io)
if(VP_SANITIZE)
  set(VP_SANITIZER_ENV "VP_SANITIZED=1;LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/sanitizer/lsan.supp;")
endif()

# Environment every test sees: the command under test, the shared data, the sources.
function(vp_test_env name)
  file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/tests/work/${name})
  set(unwind "")
  if(VP_SANITIZE AND name IN_LIST VP_SLOW_UNWIND_TESTS)
    set(unwind ":fast_unwind_on_malloc=0")
  endif()
  string(REPLACE "lsan.supp;" "lsan.supp${unwind};" sanitizer_env "${VP_SANITIZER_ENV}")
  set_tests_properties(${name} PROPERTIES SKIP_RETURN_CODE 77
    WORKING_DIRECTORY ${CMAKE_BINARY_DIR}/tests/work/${name}
    ENVIRONMENT "${sanitizer_env}OMP_WAIT_POLICY=passive;VP_BIN=$<TARGET_FILE:voxphantom>;VP_DATA=${VP_SHARED_DATA};VP_SRC=${CMAKE_SOURCE_DIR};PYTHONPATH=${CMAKE_SOURCE_DIR}/tests;PYTHONDONTWRITEBYTECODE=1;VP_DATA_DIR=${CMAKE_SOURCE_DIR}/data")
endfunction()

# vp_c_test(NAME src.c ...): a C test linked against libvoxphantom.
function(vp_c_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE voxphantom_internal vp_test_util m)
  add_test(NAME ${name} COMMAND ${name})
  vp_test_env(${name})
endfunction()

# vp_py_test(NAME script.py [args...]): a Python test run with Debian's /usr/bin/python3.
function(vp_py_test name script)
  add_test(NAME ${name} COMMAND ${VP_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/${script} ${ARGN})
  vp_test_env(${name})
endfunction()

# A fuzz build (VP_FUZZ) holds the fuzz targets only.
if(VP_FUZZ)
  add_subdirectory(fuzz)
  return()
endif()

file(GLOB vp_test_dirs LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(d ${vp_test_dirs})
  if(IS_DIRECTORY ${d} AND EXISTS ${d}/CMakeLists.txt)
    add_subdirectory(${d})
  endif()
endforeach()

# The sanitizer pass of CI (`make test-sanitize`) leaves out the tests labelled `long`
# (set_tests_properties(NAME PROPERTIES LABELS long) beside the test, with the reason): the same
# code at a size the sanitizers make slow (4-6 minutes each under ASan on 2 cores), whose paths
# smaller tests already take under the sanitizers. The ordinary build runs them all.
