velest_add_test(test_config_reader LABELS unit SOURCES config_reader_test.cpp LIBS velest_app)
