# The `voxphantom` command: one file per subcommand (cmd_*.c), listed in vp_commands.def.
file(GLOB VP_CLI_SRCS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
add_executable(voxphantom ${VP_CLI_SRCS})
target_compile_definitions(voxphantom PRIVATE VP_VERSION="${PROJECT_VERSION}")
target_include_directories(voxphantom PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(voxphantom PRIVATE voxphantom_internal)
# Option tables (vp_cli.h) name only the fields an option uses; the rest are zero on purpose.
target_compile_options(voxphantom PRIVATE -Wno-missing-field-initializers)
