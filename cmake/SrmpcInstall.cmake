# `cmake --install <build> --prefix P` (docs/install.md): the srmpc program, the static
# libraries and their public headers (installed by srmpc_add_library), the plot scripts where
# results::FindPlotScript looks for them (P/share/srmpc/plots/), the shipped models
# (P/share/srmpc/models/, found by the program through FindManifest), the Python package
# (python/CMakeLists.txt) and the CMake package: find_package(srmpc CONFIG) gives srmpc::common,
# srmpc::esp_model, srmpc::qp, srmpc::nlp, srmpc::sr_engine, srmpc::mpi, srmpc::narx, srmpc::rnmpc,
# srmpc::codegen and srmpc::results.
include(CMakePackageConfigHelpers)

set(SRMPC_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/srmpc CACHE STRING
    "Where srmpcConfig.cmake is installed, relative to the prefix")
set(SRMPC_INSTALL_DATADIR ${CMAKE_INSTALL_DATADIR}/srmpc)

install(TARGETS srmpc RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/scripts/plots/ DESTINATION ${SRMPC_INSTALL_DATADIR}/plots
        FILES_MATCHING PATTERN "*.py" PATTERN "__pycache__" EXCLUDE)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/models/ DESTINATION ${SRMPC_INSTALL_DATADIR}/models)

install(EXPORT srmpcTargets NAMESPACE srmpc:: FILE srmpcTargets.cmake
        DESTINATION ${SRMPC_INSTALL_CMAKEDIR})
# What srmpcConfig.cmake must find again for the consumer (the libraries are static, so their
# private dependencies are link dependencies too).
set(SRMPC_CONFIG_HAVE_IPOPT ${IPOPT_FOUND})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/srmpcConfig.cmake.in
                              ${CMAKE_BINARY_DIR}/srmpcConfig.cmake
                              INSTALL_DESTINATION ${SRMPC_INSTALL_CMAKEDIR})
write_basic_package_version_file(${CMAKE_BINARY_DIR}/srmpcConfigVersion.cmake
                                 VERSION ${PROJECT_VERSION} COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_BINARY_DIR}/srmpcConfig.cmake ${CMAKE_BINARY_DIR}/srmpcConfigVersion.cmake
        DESTINATION ${SRMPC_INSTALL_CMAKEDIR})
