# srmpc::mpi — the search's islands and the robustness campaigns over MPI ranks (docs/mpi.md).
# With SRMPC_WITH_MPI (cmake/SrmpcDependencies.cmake) it is OpenMPI's; without, a stand-in whose
# session refuses to start, so that `--mpi` says the build has no MPI.
if(SRMPC_WITH_MPI)
  srmpc_add_library(mpi SOURCES src/mpi_openmpi.cpp DEPS srmpc::sr_engine MPI::MPI_CXX)
else()
  srmpc_add_library(mpi SOURCES src/mpi_absent.cpp DEPS srmpc::sr_engine)
endif()
