velest_add_test(test_config_reader LABELS unit SOURCES config_reader_test.cpp LIBS velest_app)
velest_add_test(test_frontend LABELS unit SOURCES frontend_test.cpp LIBS velest_app velest_alloc_counter)
velest_add_test(test_pipeline LABELS integration SOURCES pipeline_test.cpp LIBS velest_app velest_grid_csv velest_alloc_counter)

velest_add_test(test_can_layouts LABELS unit SOURCES can_layouts_test.cpp LIBS velest_app)
