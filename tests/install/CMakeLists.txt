# install_consumer: cmake --install into <build>/tests/install_consumer/prefix, then build and run
# examples/consumer against it (and the installed Python package). Labels "install" and "slow":
# it compiles and links a small project (~10 s on an idle machine, up to 1-2 min on a loaded
# one). It needs every installed target built first (scripts/build.sh).
set(SRMPC_INSTALL_TEST_ARGS -DBUILD_DIR=${CMAKE_BINARY_DIR} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
    -DWORK_DIR=${CMAKE_BINARY_DIR}/tests/install_consumer -DLIBDIR=${CMAKE_INSTALL_LIBDIR})
if(SRMPC_CCACHE)
  list(APPEND SRMPC_INSTALL_TEST_ARGS -DCCACHE=${SRMPC_CCACHE})
endif()
if(SRMPC_BUILD_PYTHON)
  list(APPEND SRMPC_INSTALL_TEST_ARGS -DPYTHON=${Python3_EXECUTABLE} -DPYTHON_DIR=${SRMPC_PYTHON_INSTALL_DIR})
endif()
add_test(NAME install_consumer
         COMMAND ${CMAKE_COMMAND} ${SRMPC_INSTALL_TEST_ARGS} -P ${CMAKE_CURRENT_SOURCE_DIR}/install_consumer_test.cmake)
set_tests_properties(install_consumer PROPERTIES LABELS "install;slow" TIMEOUT 600)
