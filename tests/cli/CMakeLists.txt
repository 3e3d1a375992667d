# The command line itself: one option vocabulary across the commands, --help generated from the
# option tables (required options and defaults), the deprecated spellings still working.
vp_py_test(cli_options test_cli_options.py)
# The `voxphantom` command itself: process set-up shared by every subcommand.
vp_py_test(test_cli_wait_policy test_cli_wait_policy.py)
# The shared libraries each command loads: PETSc, MPI and HighGUI/Qt only where they are used.
vp_py_test(cli_petsc_qt_not_loaded test_cli_libs.py "${VP_HAVE_PETSC}")
