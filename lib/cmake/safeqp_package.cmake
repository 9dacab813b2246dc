# Exports the libraries as the CMake package `safeqp` and installs the data the
# executable and the package ship (scenarios, identification logs, plotting
# tools) under share/safeqp. The executable finds that folder relative to
# itself (bin/../share/safeqp, DataDir in apps/common.h); the package names it
# safeqp_DATA_DIR.
include(CMakePackageConfigHelpers)
set(SAFEQP_INSTALL_DATADIR ${CMAKE_INSTALL_DATADIR}/safeqp
  CACHE STRING "Installed data folder, relative to the prefix")
set(SAFEQP_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/safeqp)

install(EXPORT safeqpTargets NAMESPACE safeqp:: DESTINATION ${SAFEQP_INSTALL_CMAKEDIR})
configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/safeqpConfig.cmake.in
  ${CMAKE_BINARY_DIR}/generated/safeqpConfig.cmake
  INSTALL_DESTINATION ${SAFEQP_INSTALL_CMAKEDIR}
  PATH_VARS SAFEQP_INSTALL_DATADIR CMAKE_INSTALL_INCLUDEDIR)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/generated/safeqpConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/generated/safeqpConfig.cmake
  ${CMAKE_BINARY_DIR}/generated/safeqpConfigVersion.cmake DESTINATION ${SAFEQP_INSTALL_CMAKEDIR})

install(DIRECTORY ${PROJECT_SOURCE_DIR}/scenarios DESTINATION ${SAFEQP_INSTALL_DATADIR})
file(GLOB SAFEQP_TOOL_SCRIPTS ${PROJECT_SOURCE_DIR}/tools/*.py)
install(PROGRAMS ${SAFEQP_TOOL_SCRIPTS} DESTINATION ${SAFEQP_INSTALL_DATADIR}/tools)
