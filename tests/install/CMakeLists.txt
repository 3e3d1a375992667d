# The installed package as a user's program sees it: headers, libvoxphantom and its pkg-config file.
vp_py_test(install_pkgconfig test_install_pkgconfig.py ${CMAKE_BINARY_DIR} "${VP_SANITIZE}" "${VP_HAVE_PETSC}")
