# The `voxphantom` command itself: process set-up shared by every subcommand.
vp_py_test(test_cli_wait_policy test_cli_wait_policy.py)
