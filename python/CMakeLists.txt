# The Python package `srmpc` (docs/python.md): the pybind11 extension srmpc._core (src/) over
# sr_engine, qp and narx, plus the pure-Python layer in srmpc/ (the scikit-learn estimator, the
# QP result object, the model loaders). The build tree holds an importable copy in
# <build>/python (PYTHONPATH=<build>/python); `cmake --install` puts the package in
# <prefix>/${SRMPC_PYTHON_INSTALL_DIR}/srmpc.
set(SRMPC_PYTHON_INSTALL_DIR lib/python3/dist-packages CACHE STRING
    "Where the Python package is installed, relative to the prefix (Debian's layout)")
set(SRMPC_PYTHON_BUILD_DIR ${CMAKE_BINARY_DIR}/python)

# NO_EXTRAS: no LTO and no strip (pybind11's extras), so the module builds like the libraries.
pybind11_add_module(srmpc_python MODULE NO_EXTRAS
  src/module.cpp src/sr.cpp src/qp.cpp src/models.cpp)
set_target_properties(srmpc_python PROPERTIES OUTPUT_NAME _core
                      LIBRARY_OUTPUT_DIRECTORY ${SRMPC_PYTHON_BUILD_DIR}/srmpc)
target_link_libraries(srmpc_python PRIVATE srmpc::sr_engine srmpc::qp srmpc::narx srmpc::common)
srmpc_target_defaults(srmpc_python)

# The pure-Python files are copied next to the extension (re-copied when they change).
file(GLOB SRMPC_PYTHON_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/srmpc/*.py)
foreach(f ${SRMPC_PYTHON_FILES})
  get_filename_component(name ${f} NAME)
  configure_file(${f} ${SRMPC_PYTHON_BUILD_DIR}/srmpc/${name} COPYONLY)
endforeach()

install(TARGETS srmpc_python LIBRARY DESTINATION ${SRMPC_PYTHON_INSTALL_DIR}/srmpc)
install(FILES ${SRMPC_PYTHON_FILES} DESTINATION ${SRMPC_PYTHON_INSTALL_DIR}/srmpc)

# The pytest files in tests/ are registered with ctest by tests/python/CMakeLists.txt.
