# safeqp_ident (core + Ceres): log loading, model verification and fitting.
file(GLOB SAFEQP_IDENT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/safeqp/ident/*.cc)
add_library(safeqp_ident ${SAFEQP_IDENT_SOURCES})
target_include_directories(safeqp_ident PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}> PRIVATE ${HDF5_INCLUDE_DIRS})
# safeqp_io is public: the module's messages are safeqp::LoadMessage (io/scenario_loader.h).
find_package(Threads REQUIRED)
target_link_libraries(safeqp_ident PUBLIC safeqp_core safeqp_io PRIVATE Ceres::ceres yaml-cpp Threads::Threads
                      ${HDF5_C_LIBRARIES})

# Part of the installed package as safeqp::ident (lib/cmake/safeqp_package.cmake).
add_library(safeqp::ident ALIAS safeqp_ident)
set_target_properties(safeqp_ident PROPERTIES EXPORT_NAME ident POSITION_INDEPENDENT_CODE ON)
install(TARGETS safeqp_ident EXPORT safeqpTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
# ident/json.h is a build-tree header (nlohmann-json stays out of the package).
install(DIRECTORY safeqp/ident DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/safeqp
  FILES_MATCHING PATTERN "*.h" PATTERN "json.h" EXCLUDE)
install(DIRECTORY data/ DESTINATION ${SAFEQP_INSTALL_DATADIR}/identification/data
  PATTERN bad EXCLUDE)
