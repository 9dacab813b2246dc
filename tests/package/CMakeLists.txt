# A program built against an installed safeqp (find_package(safeqp)): the
# package test (tests/package/run_package_test.cmake) installs safeqp into a
# temporary prefix and builds this project with CMAKE_PREFIX_PATH set to it.
cmake_minimum_required(VERSION 3.16)
project(safeqp_consumer LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(safeqp 0.1 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)  # The consumer's own JSON output.

add_executable(safeqp_consumer consumer.cc)
target_link_libraries(safeqp_consumer PRIVATE safeqp::io safeqp::core nlohmann_json::nlohmann_json)
if(safeqp_HAS_IDENT)
  target_link_libraries(safeqp_consumer PRIVATE safeqp::ident)
  target_compile_definitions(safeqp_consumer PRIVATE CONSUMER_WITH_IDENT)
endif()
target_compile_definitions(safeqp_consumer PRIVATE SAFEQP_DATA="${safeqp_DATA_DIR}")
