# srmpc::sr_engine — multi-population evolutionary symbolic regression in the style of PySR:
# postfix expressions and their interpreter, mutations, Ceres constant fitting, TBB islands,
# Pareto-front JSON, checkpoints. A general tool for any CSV; it depends on no other srmpc
# module but common.
srmpc_add_library(sr_engine
  SOURCES
    src/operators.cpp
    src/expression.cpp
    src/interpreter.cpp
    src/fast_math.cpp
    src/simplify.cpp
    src/options.cpp
    src/dataset.cpp
    src/constant_fitter.cpp
    src/mutation.cpp
    src/search.cpp
    src/prune.cpp
    src/checkpoint.cpp
    src/pareto.cpp
    src/progress.cpp
    src/parser.cpp
    src/export.cpp
    src/template.cpp
    src/free_run.cpp
  DEPS srmpc::common Eigen3::Eigen Ceres::ceres nlohmann_json::nlohmann_json
  PRIVATE_DEPS TBB::tbb)
