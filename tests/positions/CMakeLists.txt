# Positions on real heads: the 10-10 system against closed forms on a sphere, landmark files,
# landmarks found on the skin (the phantom's built-in ones, Colin27 against published MNI
# positions), caps, regions and the shipped tissue tables.
vp_c_test(test_positions1010 ${CMAKE_CURRENT_SOURCE_DIR}/test_positions1010.c)
target_include_directories(test_positions1010 PRIVATE ${CMAKE_SOURCE_DIR}/fd_solver ${CMAKE_SOURCE_DIR}/voxelize)
vp_py_test(landmarks_files test_landmarks_files.py)
vp_py_test(landmarks_phantom test_landmarks_phantom.py)
vp_py_test(landmarks_colin27 test_landmarks_colin27.py)
vp_py_test(landmarks_colin27_surfaces test_landmarks_colin27_surfaces.py)
vp_py_test(regions test_regions.py)
vp_py_test(conventions test_conventions.py)
