# The Python package's tests (python/tests/, docs/python.md#tests): pytest under the configured
# interpreter (/usr/bin/python3 by default), one ctest test per file, label "python".
# PYTHONPATH is the build tree's package (<build>/python). pytest exits 5 when it collects no
# test; ctest counts any non-zero exit as a failure, so an empty or mis-collected file fails too.
file(GLOB SRMPC_PYTHON_TESTS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/python/tests/test_*.py)
foreach(t ${SRMPC_PYTHON_TESTS})
  get_filename_component(name ${t} NAME_WE)
  add_test(NAME python_${name}
           COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${CMAKE_BINARY_DIR}/python
                   SRMPC_BIN_DIR=${CMAKE_BINARY_DIR}/bin SRMPC_SOURCE_DIR=${PROJECT_SOURCE_DIR}
                   PYTHONDONTWRITEBYTECODE=1
                   ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${t}
           WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
  set_tests_properties(python_${name} PROPERTIES LABELS python)
endforeach()
