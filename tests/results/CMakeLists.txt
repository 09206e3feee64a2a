# The HTML run report (srmpc report), its plot scripts and the headless-Chromium render check.
srmpc_add_test(results_report_tests SOURCES report_test.cpp DEPS srmpc::results)
