# safeqp_ident (core + Ceres): log loading, model verification and fitting.
file(GLOB SAFEQP_IDENT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/safeqp/ident/*.cc)
add_library(safeqp_ident ${SAFEQP_IDENT_SOURCES})
target_include_directories(safeqp_ident PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}> PRIVATE ${HDF5_INCLUDE_DIRS})
# safeqp_io is public: the module's messages are safeqp::LoadMessage (io/scenario_loader.h).
find_package(Threads REQUIRED)
target_link_libraries(safeqp_ident PUBLIC safeqp_core safeqp_io PRIVATE Ceres::ceres yaml-cpp Threads::Threads
                      ${HDF5_C_LIBRARIES})
