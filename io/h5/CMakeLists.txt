# libvp_h5.so: every file that includes hdf5.h (the openEMS, gprMax and MEEP exporters, the
# leadfield file) behind vp_h5_module.h, loaded on first use by io/h5_load.c (core/vp_module.h).
vp_loadable_module(vp_h5 h5 h5_module.c export_h5.c export_openems.c export_gprmax.c export_meep.c leadfield_h5.c)
target_include_directories(vp_h5 PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_SOURCE_DIR}/io ${CMAKE_SOURCE_DIR}/core)
target_link_libraries(vp_h5 PRIVATE hdf5::hdf5 m)
