include(GNUInstallDirs)

# safeqp_core: Eigen only. Geometry, QP, safety filters, maps.
add_library(safeqp_core
  safeqp/core/actuation.cc
  safeqp/core/barrier.cc
  safeqp/core/command.cc
  safeqp/core/filter_map.cc
  safeqp/core/neighbor_culling.cc
  safeqp/core/paper_claims.cc
  safeqp/core/positive_basis.cc
  safeqp/core/qp_solver.cc
  safeqp/core/robust_stats.cc
  safeqp/core/run_metrics.cc
  safeqp/core/safety_filter.cc
  safeqp/core/scenario.cc
  safeqp/core/scenario_world.cc
  safeqp/core/simulator.cc
  safeqp/core/spatial_index.cc
  safeqp/core/sweep.cc
  safeqp/core/thread_pool.cc
)
target_include_directories(safeqp_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
  $<BUILD_INTERFACE:${CMAKE_BINARY_DIR}/generated>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
find_package(Threads REQUIRED)
target_link_libraries(safeqp_core PUBLIC Eigen3::Eigen Threads::Threads)

# safeqp_io: scenario loading (yaml-cpp) and HDF5 writers.
add_library(safeqp_io
  safeqp/io/scenario_loader.cc
  safeqp/io/h5_reader.cc
  safeqp/io/h5_writer.cc
  safeqp/io/claims_json.cc
  safeqp/io/json.cc
  safeqp/io/trace_writer.cc
  safeqp/io/map_writer.cc
  safeqp/io/run_plan.cc
  safeqp/io/sweep_loader.cc
  safeqp/io/sweep_engine.cc
  safeqp/io/results_table.cc
  safeqp/io/units.cc
  safeqp/io/result_compare.cc
  safeqp/io/output_guard.cc
  safeqp/io/yaml_guard.cc
)
target_include_directories(safeqp_io PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
  $<BUILD_INTERFACE:${HDF5_INCLUDE_DIRS}> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(safeqp_io PUBLIC safeqp_core PRIVATE yaml-cpp ${HDF5_C_LIBRARIES})
# nlohmann-json (header-only) for io/json.h, the one JSON path: public inside
# the build tree (ident and apps include io/json.h), absent from the installed
# package, which does not install io/json.h.
target_link_libraries(safeqp_io PUBLIC $<BUILD_INTERFACE:nlohmann_json::nlohmann_json>)

# The installed package (find_package(safeqp)): safeqp::core, safeqp::io and,
# with the identification module, safeqp::ident; headers under
# include/safeqp/{core,io,ident}; the shipped data under share/safeqp.
add_library(safeqp::core ALIAS safeqp_core)
add_library(safeqp::io ALIAS safeqp_io)
# Position-independent so that shared libraries (the Python module,
# lib/python) can link them.
set_target_properties(safeqp_core PROPERTIES EXPORT_NAME core POSITION_INDEPENDENT_CODE ON)
set_target_properties(safeqp_io PROPERTIES EXPORT_NAME io POSITION_INDEPENDENT_CODE ON)
install(TARGETS safeqp_core safeqp_io EXPORT safeqpTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY safeqp/core safeqp/io DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/safeqp
  FILES_MATCHING PATTERN "*.h" PATTERN "json.h" EXCLUDE)
install(FILES ${CMAKE_BINARY_DIR}/generated/safeqp/core/version.h
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/safeqp/core)
include(cmake/safeqp_package.cmake)
