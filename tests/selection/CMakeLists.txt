# Conformal calibration of the back-offs and the risk curve (hand cases, determinism, a small
# calibration whose controller violates less than the uncalibrated one on fresh episodes).
srmpc_add_test(selection_tests SOURCES conformal_test.cpp calibration_test.cpp
               DEPS srmpc::selection srmpc::rnmpc)
