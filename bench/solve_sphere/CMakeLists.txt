# Convergence of the tDCS solve on the analytic spheres (run.sh); it runs the test binary
# tests/fd_solver/test_solve_sphere, which the test suite builds.
