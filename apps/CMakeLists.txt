add_executable(safeqp
  main.cc
  actions.cc
  bench_suite.cc
  cmd_bench.cc
  cmd_compare.cc
  cmd_map.cc
  cmd_qp.cc
  cmd_reproduce.cc
  cmd_run.cc
  cmd_sweep.cc
  common.cc
  subprocess.cc
)
find_package(Threads REQUIRED)
target_link_libraries(safeqp PRIVATE safeqp_io safeqp_core Threads::Threads)
if(SAFEQP_BUILD_IDENT)
  target_sources(safeqp PRIVATE cmd_verify.cc cmd_identify.cc cmd_replay.cc)
  target_link_libraries(safeqp PRIVATE safeqp_ident)
  target_compile_definitions(safeqp PRIVATE SAFEQP_WITH_IDENT)
endif()
# Where the shipped data is (DataDir in common.h): bin/../share/safeqp once
# installed, the source tree for the executable of this build tree.
file(RELATIVE_PATH safeqp_data_from_bin /prefix/${CMAKE_INSTALL_BINDIR} /prefix/${SAFEQP_INSTALL_DATADIR})
set_source_files_properties(common.cc PROPERTIES COMPILE_DEFINITIONS
  "SAFEQP_DATA_DIR_FROM_BIN=\"${safeqp_data_from_bin}\";SAFEQP_BUILD_EXE_DIR=\"${CMAKE_CURRENT_BINARY_DIR}\";SAFEQP_BUILD_SOURCE_DIR=\"${PROJECT_SOURCE_DIR}\"")

# Build identity for `safeqp bench` results: build type, flags, and the commit
# (regenerated at every build by build_commit.cmake).
string(TOUPPER "${CMAKE_BUILD_TYPE}" safeqp_build_type_upper)
get_directory_property(safeqp_compile_options COMPILE_OPTIONS)
string(REPLACE ";" " " safeqp_compile_options "${safeqp_compile_options}")
string(STRIP "${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${safeqp_build_type_upper}} ${safeqp_compile_options}"
  safeqp_build_flags)
set_source_files_properties(cmd_bench.cc PROPERTIES COMPILE_DEFINITIONS
  "SAFEQP_BUILD_TYPE=\"${CMAKE_BUILD_TYPE}\";SAFEQP_BUILD_FLAGS=\"${safeqp_build_flags}\"")
add_custom_target(safeqp_build_commit
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
    -DOUT=${CMAKE_BINARY_DIR}/generated/safeqp_build_commit.h
    -P ${CMAKE_CURRENT_SOURCE_DIR}/build_commit.cmake
  BYPRODUCTS ${CMAKE_BINARY_DIR}/generated/safeqp_build_commit.h
  COMMENT "Recording the commit for safeqp bench")
add_dependencies(safeqp safeqp_build_commit)
target_include_directories(safeqp PRIVATE ${CMAKE_BINARY_DIR}/generated)
if(TARGET CLI11::CLI11)
  target_link_libraries(safeqp PRIVATE CLI11::CLI11)
endif()
install(TARGETS safeqp RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# Bash completion (static, tools/safeqp-completion.bash) and, when help2man is
# found, the man page generated from the --help texts (apps/man_page.cmake).
include(GNUInstallDirs)
install(FILES ${PROJECT_SOURCE_DIR}/tools/safeqp-completion.bash
  DESTINATION ${CMAKE_INSTALL_DATADIR}/bash-completion/completions RENAME safeqp)
find_program(SAFEQP_HELP2MAN help2man)
if(SAFEQP_HELP2MAN)
  add_custom_command(OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/safeqp.1
    COMMAND ${CMAKE_COMMAND} -DSAFEQP=$<TARGET_FILE:safeqp> -DHELP2MAN=${SAFEQP_HELP2MAN}
      -DOUT=${CMAKE_CURRENT_BINARY_DIR}/safeqp.1 -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
      -DDATA_DIR=${CMAKE_INSTALL_PREFIX}/${SAFEQP_INSTALL_DATADIR}
      -P ${CMAKE_CURRENT_SOURCE_DIR}/man_page.cmake
    DEPENDS safeqp ${CMAKE_CURRENT_SOURCE_DIR}/man_page.cmake
    COMMENT "Generating the man page safeqp.1 (help2man)")
  add_custom_target(safeqp_man ALL DEPENDS ${CMAKE_CURRENT_BINARY_DIR}/safeqp.1)
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/safeqp.1 DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
else()
  message(STATUS "help2man not found: no man page (Debian package help2man)")
endif()
