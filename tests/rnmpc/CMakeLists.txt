srmpc_add_test(rnmpc_tests
  SOURCES offset_free_filter_test.cpp scenario_test.cpp metrics_test.cpp
          mechanistic_predictor_test.cpp nmpc_test.cpp
  DEPS srmpc::rnmpc)
