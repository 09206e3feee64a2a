# The general SQP and the IPOPT backend on small NLPs with known solutions, and the
# Hock-Schittkowski problems of tests/data/hs (published optima).
srmpc_add_test(nlp_tests
  SOURCES sqp_solver_test.cpp hs_nlp_test.cpp
  DEPS srmpc::nlp srmpc::sr_engine)
