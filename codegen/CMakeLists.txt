# srmpc::codegen — `srmpc codegen`: an SR controller of the models manifest written out as a
# dependency-free C99 package (docs/codegen.md). The package's fixed runtime (runtime/*.c, *.h)
# is embedded into the library at configure time (runtime_sources.cpp in the build folder);
# editing a runtime file re-runs the configuration.
set(SRMPC_CODEGEN_RUNTIME srmpc_controller.h srmpc_internal.h srmpc_qp.h srmpc_qp.c
                          srmpc_runtime.c)
set(SRMPC_CODEGEN_EMBED "${CMAKE_CURRENT_BINARY_DIR}/runtime_sources.cpp")
set(_body "// Generated from codegen/runtime/ by codegen/CMakeLists.txt; do not edit.\n")
string(APPEND _body "#include \"emit.h\"\n\nnamespace srmpc::codegen {\n\n")
string(APPEND _body "const std::vector<GeneratedFile>& RuntimeSources() {\n")
string(APPEND _body "  static const std::vector<GeneratedFile> files = {\n")
foreach(f ${SRMPC_CODEGEN_RUNTIME})
  set(_path "${CMAKE_CURRENT_SOURCE_DIR}/runtime/${f}")
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${_path}")
  file(READ "${_path}" _text)
  string(APPEND _body "      {\"${f}\", R\"srmpc_runtime(${_text})srmpc_runtime\"},\n")
endforeach()
string(APPEND _body "  };\n  return files;\n}\n\n}  // namespace srmpc::codegen\n")
file(CONFIGURE OUTPUT "${SRMPC_CODEGEN_EMBED}" CONTENT "${_body}" @ONLY)

srmpc_add_library(codegen
  SOURCES src/codegen.cpp src/emit.cpp src/package_files.cpp ${SRMPC_CODEGEN_EMBED}
  DEPS srmpc::rnmpc srmpc::narx srmpc::sr_engine srmpc::esp_model srmpc::common)
