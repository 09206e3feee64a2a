# srmpc::nlp — dense nonlinear programs (nlp.h), our line-search SQP on srmpc::qp (sqp_solver.h)
# and the IPOPT peer backend (ipopt_backend.h). Depends on qp and common only.
srmpc_add_library(nlp
  SOURCES src/sqp_solver.cpp src/ipopt_backend.cpp
  DEPS srmpc::qp srmpc::common Eigen3::Eigen)
# IPOPT is the peer backend only (--solver ipopt); without it IpoptBackend reports kUnavailable.
if(IPOPT_FOUND)
  target_link_libraries(srmpc_nlp PRIVATE PkgConfig::IPOPT)
  set_source_files_properties(src/ipopt_backend.cpp PROPERTIES COMPILE_DEFINITIONS SRMPC_HAVE_IPOPT=1)
endif()
