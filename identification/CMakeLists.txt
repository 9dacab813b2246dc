# safeqp_ident (core + Ceres): log loading, model verification and fitting.
file(GLOB SAFEQP_IDENT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/ident/*.cc)
add_library(safeqp_ident ${SAFEQP_IDENT_SOURCES})
target_include_directories(safeqp_ident PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(safeqp_ident PUBLIC safeqp_core PRIVATE Ceres::ceres safeqp_io)
