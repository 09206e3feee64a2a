# srmpc::mpi (docs/mpi.md). The runs under mpirun are cases of mpi_cli_test.py, each a ctest
# test "MpiCli.<case>" that skips (exit 77) only when srmpc was built without MPI. The stand-in
# of builds without MPI is compiled into a test of its own, so that its message is checked in
# every build.
set(MPI_CLI_CASES sync_equals_one_rank recovers_known_law resume killed_rank robustness async_known_law
    async_never_waits flags)
if(SRMPC_WITH_MPI)
  set(MPI_TEST_WITH ON)
else()
  set(MPI_TEST_WITH OFF)
endif()
foreach(case ${MPI_CLI_CASES})
  add_test(NAME MpiCli.${case}
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/mpi_cli_test.py
                   $<TARGET_FILE:srmpc> ${PROJECT_SOURCE_DIR} ${MPI_TEST_WITH} ${case})
  # Sanitizer builds: OpenMPI's own allocations that live until exit are not leaks of ours
  # (lsan.supp). Its plug-ins stay loaded (disable_dlclose) and LSan unwinds slowly, so that the
  # reported stacks name libmpi and the plug-ins instead of "<unknown module>" and the
  # suppressions can match. The ranks inherit the environment from mpirun.
  set_tests_properties(MpiCli.${case} PROPERTIES LABELS "cli;mpi" SKIP_RETURN_CODE 77 TIMEOUT 300
                       ENVIRONMENT "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp:fast_unwind_on_malloc=0;OMPI_MCA_mca_base_component_disable_dlclose=1;PMIX_MCA_mca_base_component_disable_dlclose=1")
endforeach()

srmpc_add_test(mpi_absent_test SOURCES mpi_absent_test.cpp ${PROJECT_SOURCE_DIR}/mpi/src/mpi_absent.cpp
               DEPS srmpc::sr_engine)
target_include_directories(mpi_absent_test PRIVATE ${PROJECT_SOURCE_DIR}/mpi/include)
