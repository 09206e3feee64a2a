# srmpc::qp — dense dual active-set QP solver (Goldfarb–Idnani with Givens updates, proximal
# outer loop for singular P, Ruiz scaling, elastic mode) with an OSQP-shaped API, and the reader
# of the JSON problem files (format: docs/formats.md, "QP problem JSON").
srmpc_add_library(qp
  SOURCES src/dual_active_set.cpp src/scaling.cpp src/settings.cpp src/solver.cpp
          src/problem_io.cpp
  DEPS Eigen3::Eigen srmpc::common)
