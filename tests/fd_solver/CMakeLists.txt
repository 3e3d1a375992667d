# Solver numerics: slabs, multigrid, pure-Neumann, reciprocity, floating parts and bad input, the
# analytic sphere reference. The app helper appends its tests below.
add_library(vp_sphere_ref STATIC ${CMAKE_CURRENT_SOURCE_DIR}/sphere_ref.c)
target_include_directories(vp_sphere_ref PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(vp_sphere_ref PUBLIC m)

foreach(t test_fd_slabs test_fd_multigrid test_fd_neumann test_fd_reciprocity test_fd_floating test_fd_subvoxel
          test_fd_thin_layers)
  vp_c_test(${t} ${CMAKE_CURRENT_SOURCE_DIR}/${t}.c)
  target_include_directories(${t} PRIVATE ${CMAKE_SOURCE_DIR}/fd_solver)
endforeach()
vp_c_test(test_fd_sphere_ref ${CMAKE_CURRENT_SOURCE_DIR}/test_fd_sphere_ref.c)
target_link_libraries(test_fd_sphere_ref PRIVATE vp_sphere_ref)

# Application layer (electrodes, montages, fields, metrics, outputs): the solver-app helper's tests.
foreach(t test_solve_electrodes test_solve_metrics test_solve_head test_solve_reciprocity)
  vp_c_test(${t} ${CMAKE_CURRENT_SOURCE_DIR}/${t}.c)
  target_include_directories(${t} PRIVATE ${CMAKE_SOURCE_DIR}/fd_solver ${CMAKE_SOURCE_DIR}/voxelize)
endforeach()
vp_py_test(test_solve_bad_input test_solve_bad_input.py)
vp_py_test(test_solve_outputs test_solve_outputs.py)
vp_py_test(test_solve_table53 test_solve_table53.py)
vp_py_test(test_solve_gabriel test_solve_gabriel.py)
# the analytic spheres at 1 mm, one case per test (the binary also prints the convergence table rows)
add_executable(test_solve_sphere ${CMAKE_CURRENT_SOURCE_DIR}/test_solve_sphere.c)
target_link_libraries(test_solve_sphere PRIVATE voxphantom_lib vp_test_util vp_sphere_ref m)
target_include_directories(test_solve_sphere PRIVATE ${CMAKE_SOURCE_DIR}/fd_solver ${CMAKE_SOURCE_DIR}/voxelize)
foreach(c 3shell 4shell)
  add_test(NAME test_solve_sphere_${c} COMMAND test_solve_sphere ${c} 1 default check)
  vp_test_env(test_solve_sphere_${c})
endforeach()
# the sub-voxel interfaces lower both errors against the harmonic faces (2 mm: fast)
add_test(NAME test_solve_sphere_subvoxel_gain COMMAND test_solve_sphere 3shell 2 compare)
vp_test_env(test_solve_sphere_subvoxel_gain)
