# Conformal calibration of the back-offs and the risk curve (hand cases, determinism, a small
# calibration whose controller violates less than the uncalibrated one on fresh episodes).
srmpc_add_test(selection_tests SOURCES conformal_test.cpp calibration_test.cpp
               DEPS srmpc::selection srmpc::rnmpc)
add_dependencies(selection_tests srmpc)
# Constraint members from the fronts by band coverage (ensemble select --fronts) and the
# manifest rules (manifest build); both run the CLI on tiny files too.
srmpc_add_test(selection_front_tests SOURCES ensemble_cover_test.cpp manifest_build_test.cpp
               DEPS srmpc::selection srmpc::rnmpc srmpc::sr_engine)
add_dependencies(selection_front_tests srmpc)
