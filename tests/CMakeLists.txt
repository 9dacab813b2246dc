# Every tests/test_*.cc is a Catch2 source of one test binary. Cases tagged
# [slow] are excluded from the default label set: run them with `ctest -L slow`.
file(GLOB SAFEQP_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cc)
# The identification tests build with the module (SAFEQP_BUILD_IDENT).
if(NOT SAFEQP_BUILD_IDENT)
  list(FILTER SAFEQP_TEST_SOURCES EXCLUDE REGEX "test_ident_[^/]*\\.cc$")
endif()
add_executable(safeqp_tests main.cc alloc_counter.cc ${SAFEQP_TEST_SOURCES})
target_link_libraries(safeqp_tests PRIVATE safeqp_io safeqp_core yaml-cpp Catch2::Catch2)
if(SAFEQP_BUILD_IDENT)
  target_link_libraries(safeqp_tests PRIVATE safeqp_ident)
  target_compile_definitions(safeqp_tests PRIVATE SAFEQP_WITH_IDENT)
endif()
target_compile_definitions(safeqp_tests PRIVATE
  SAFEQP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  SAFEQP_BINARY="$<TARGET_FILE:safeqp>")
add_dependencies(safeqp_tests safeqp)

# Every Catch2 case is its own ctest test, named after the case (the list is
# read from the binary after each build: catch_discover_tests, Debian's catch2
# CMake module). Labels: "fast" for the default set, "slow" for [slow] cases,
# so `ctest -L fast` runs the fast part and `ctest -j2` runs cases in
# parallel. Cases that run the safeqp executable use a fresh mkdtemp sandbox
# each (cli_sandbox.h) and temporary files named after the process id, so
# parallel processes never share a path. A case name must not begin with '-' (Catch would
# read it as an option) nor contain ';' or an unbalanced '[' or ']' (CMake's
# list syntax would split or join names).
include(Catch)
catch_discover_tests(safeqp_tests TEST_SPEC "~[slow]" TEST_LIST safeqp_fast_tests
  PROPERTIES LABELS fast)
catch_discover_tests(safeqp_tests TEST_SPEC "[slow]" TEST_LIST safeqp_slow_tests
  PROPERTIES LABELS slow)

# The figure tools (tools/plot_*.py, animate_trace.py) on files the built safeqp
# writes, their --json numbers against the tables and traces (pytest, python3-pytest).
add_test(NAME figures
  COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/test_figures.py)
set_tests_properties(figures PROPERTIES LABELS "fast"
  ENVIRONMENT "SAFEQP_BINARY=$<TARGET_FILE:safeqp>;SAFEQP_SOURCE_DIR=${PROJECT_SOURCE_DIR};MPLBACKEND=Agg")

# The installed package: `cmake --install` into a fresh prefix, the installed
# executable's data folder, and tests/package (find_package(safeqp)) built
# against the prefix and compared with the installed `safeqp qp --json`.
add_test(NAME package
  COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${CMAKE_BINARY_DIR} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/package_test -P ${CMAKE_CURRENT_SOURCE_DIR}/package/run_package_test.cmake)
set_tests_properties(package PROPERTIES LABELS "slow")

# The Python module (lib/python) against the CLI's numbers and messages (pytest).
if(TARGET safeqp_python)
  add_test(NAME python_module
    COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python)
  set_tests_properties(python_module PROPERTIES LABELS "fast"
    ENVIRONMENT "SAFEQP_BINARY=$<TARGET_FILE:safeqp>;SAFEQP_SOURCE_DIR=${PROJECT_SOURCE_DIR};SAFEQP_PYTHON_DIR=$<TARGET_FILE_DIR:safeqp_python>")
endif()
# Self-describing files: units on every dataset, texts as variable-length UTF-8 strings,
# crowds above 64 KiB of scenario text (pytest on files the built safeqp writes).
add_test(NAME self_describing_files
  COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/test_files.py)
set_tests_properties(self_describing_files PROPERTIES LABELS "fast"
  ENVIRONMENT "SAFEQP_BINARY=$<TARGET_FILE:safeqp>;SAFEQP_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
# One CLI convention: the bash completion against every --help, --set on every
# subcommand reading a scenario (sweep: its base), the man page (help2man).
if(SAFEQP_HELP2MAN)
  set(safeqp_has_help2man 1)
else()
  set(safeqp_has_help2man 0)
endif()
add_test(NAME cli_conventions
  COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/test_cli_conventions.py)
set_tests_properties(cli_conventions PROPERTIES LABELS "fast"
  ENVIRONMENT "SAFEQP_BINARY=$<TARGET_FILE:safeqp>;SAFEQP_SOURCE_DIR=${PROJECT_SOURCE_DIR};SAFEQP_BUILD_DIR=${CMAKE_BINARY_DIR};SAFEQP_HAS_HELP2MAN=${safeqp_has_help2man}")
