add_executable(safeqp
  main.cc
  cmd_map.cc
  cmd_qp.cc
  cmd_run.cc
  common.cc
)
target_link_libraries(safeqp PRIVATE safeqp_io safeqp_core)
if(TARGET CLI11::CLI11)
  target_link_libraries(safeqp PRIVATE CLI11::CLI11)
endif()
install(TARGETS safeqp RUNTIME DESTINATION bin)
