# The demo report (voxphantom report) on a 4 mm demo, opened in headless Chromium.
vp_py_test(report_demo test_report.py)
set_tests_properties(report_demo PROPERTIES TIMEOUT 600)
