# safeqp_core: Eigen only. Geometry, QP, safety filters, maps.
add_library(safeqp_core
  core/actuation.cc
  core/barrier.cc
  core/command.cc
  core/filter_map.cc
  core/json.cc
  core/positive_basis.cc
  core/qp_solver.cc
  core/safety_filter.cc
  core/scenario.cc
  core/scenario_world.cc
  core/simulator.cc
  core/sweep.cc
)
target_include_directories(safeqp_core PUBLIC
  ${CMAKE_CURRENT_SOURCE_DIR}
  ${CMAKE_BINARY_DIR}/generated)
target_link_libraries(safeqp_core PUBLIC Eigen3::Eigen)

# safeqp_io: scenario loading (yaml-cpp) and HDF5 writers.
add_library(safeqp_io
  io/scenario_loader.cc
  io/h5_writer.cc
  io/trace_writer.cc
  io/sweep_loader.cc
  io/results_table.cc
)
target_include_directories(safeqp_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${HDF5_INCLUDE_DIRS})
target_link_libraries(safeqp_io PUBLIC safeqp_core PRIVATE yaml-cpp ${HDF5_C_LIBRARIES})
