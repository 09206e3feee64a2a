# Google Benchmark executables, one folder per module. Run them from build/bin; figures are
# reported in docs/results/.
foreach(module esp_model qp sr_engine narx rnmpc codegen)
  add_subdirectory(${module})
endforeach()
