srmpc_add_test(rnmpc_tests
  SOURCES offset_free_filter_test.cpp scenario_test.cpp metrics_test.cpp
          mechanistic_predictor_test.cpp nmpc_test.cpp nmpc_problem_test.cpp
  DEPS srmpc::rnmpc srmpc::sr_engine)
# The SR controllers (manifest -> models, scheduling, offset-free closed loops on the plant).
srmpc_add_test(rnmpc_controllers_tests SOURCES controllers_test.cpp DEPS srmpc::results)
# Robustness campaigns: draws, statistics (Wilson, McNemar), episodes.csv, aggregates.
srmpc_add_test(rnmpc_robustness_tests SOURCES robustness_test.cpp DEPS srmpc::rnmpc)
