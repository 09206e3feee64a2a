srmpc_add_test(common_tests
  SOURCES csv_test.cpp atomic_file_test.cpp json_io_test.cpp random_test.cpp format_test.cpp
          json_reader_test.cpp flag_list_test.cpp
  DEPS srmpc::common)
