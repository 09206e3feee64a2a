# The `srmpc` command-line program: one file per subcommand (cmd_<name>.cpp), each registering
# itself with the command table in command.h. It links every library; it holds no algorithm of
# its own.
file(GLOB SRMPC_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/srmpc/*.cpp)
add_executable(srmpc ${SRMPC_CLI_SOURCES})
target_link_libraries(srmpc PRIVATE Boost::program_options nlohmann_json::nlohmann_json TBB::tbb)
target_link_libraries(srmpc PRIVATE srmpc::common srmpc::esp_model srmpc::qp srmpc::nlp
                                    srmpc::sr_engine srmpc::mpi srmpc::narx srmpc::rnmpc srmpc::selection srmpc::codegen
                                    srmpc::results)
srmpc_target_defaults(srmpc)
# Where the program finds shipped files (models/manifest.json, scripts/plots/) when it is not run
# from the source tree: the source tree it was built from.
target_compile_definitions(srmpc PRIVATE SRMPC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
