add_executable(safeqp
  main.cc
  actions.cc
  cmd_bench.cc
  cmd_map.cc
  cmd_qp.cc
  cmd_reproduce.cc
  cmd_run.cc
  cmd_sweep.cc
  common.cc
)
find_package(Threads REQUIRED)
target_link_libraries(safeqp PRIVATE safeqp_io safeqp_core Threads::Threads)
if(SAFEQP_BUILD_IDENT)
  target_sources(safeqp PRIVATE cmd_verify.cc cmd_identify.cc cmd_replay.cc)
  target_link_libraries(safeqp PRIVATE safeqp_ident)
  target_compile_definitions(safeqp PRIVATE SAFEQP_WITH_IDENT)
endif()
target_compile_definitions(safeqp PRIVATE SAFEQP_DEFAULT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
if(TARGET CLI11::CLI11)
  target_link_libraries(safeqp PRIVATE CLI11::CLI11)
endif()
install(TARGETS safeqp RUNTIME DESTINATION bin)
