# All third-party dependencies come from Debian packages (see third_party_notes/).
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Ceres 2.1 REQUIRED)
find_package(TBB REQUIRED)
find_package(Boost 1.74 REQUIRED COMPONENTS program_options)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(SUNDIALS 6.4 REQUIRED)
find_package(Threads REQUIRED)
if(SRMPC_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
if(SRMPC_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()
# IPOPT (the NLP peer) ships only a pkg-config file on Debian.
find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT IMPORTED_TARGET ipopt)

# Python bindings (python/, optional): pybind11 and numpy from Debian, built for Debian's
# interpreter. A pyenv or virtualenv python3 earlier on PATH usually lacks python3-numpy and
# python3-sklearn, so /usr/bin/python3 is the default when it exists (override with
# -DPython3_EXECUTABLE=...).
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter for the bindings and the Python tests")
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module QUIET)
if(Python3_FOUND)
  find_package(pybind11 2.10 CONFIG QUIET)
endif()

# MPI (optional, docs/mpi.md): `srmpc fit --mpi` and `srmpc robustness --mpi`. Debian's OpenMPI
# (libopenmpi-dev, openmpi-bin). SRMPC_WITH_MPI defaults to ON when MPI is found; ON without
# MPI is a configure error, OFF builds the stand-in that refuses --mpi.
find_package(MPI COMPONENTS CXX QUIET)
option(SRMPC_WITH_MPI "Build the MPI runs of fit and robustness (needs libopenmpi-dev)" ${MPI_CXX_FOUND})
if(SRMPC_WITH_MPI AND NOT MPI_CXX_FOUND)
  message(FATAL_ERROR "SRMPC_WITH_MPI is ON but no MPI C++ library was found (Debian libopenmpi-dev)")
endif()
