velest_add_test(test_alloc_counter LABELS "unit;threads" SOURCES alloc_counter_test.cpp LIBS velest_platform velest_alloc_counter)
velest_add_test(test_periodic LABELS "unit" SOURCES periodic_test.cpp LIBS velest_platform velest_alloc_counter)
velest_add_test(test_telemetry LABELS "unit;threads" SOURCES telemetry_test.cpp LIBS velest_platform velest_alloc_counter)
velest_add_test(test_signals LABELS "unit;threads" SOURCES signals_test.cpp LIBS velest_platform)
