# The Python module `safeqp` (pybind11; built when Debian's pybind11-dev is
# installed): scenarios, filters, simulation and model verification with numpy
# arrays in and out. tests/python runs it against the CLI.
pybind11_add_module(safeqp_python safeqp_module.cc)
set_target_properties(safeqp_python PROPERTIES OUTPUT_NAME safeqp)
target_link_libraries(safeqp_python PRIVATE safeqp_io safeqp_core)
if(SAFEQP_BUILD_IDENT)
  target_link_libraries(safeqp_python PRIVATE safeqp_ident)
  target_compile_definitions(safeqp_python PRIVATE SAFEQP_WITH_IDENT)
endif()
# Installed next to the libraries: PYTHONPATH=<prefix>/lib/python3/dist-packages.
set(SAFEQP_INSTALL_PYTHONDIR ${CMAKE_INSTALL_LIBDIR}/python3/dist-packages
  CACHE STRING "Installed Python module folder, relative to the prefix")
install(TARGETS safeqp_python LIBRARY DESTINATION ${SAFEQP_INSTALL_PYTHONDIR})
