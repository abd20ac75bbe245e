velest_add_test(test_alloc_counter LABELS "unit;threads" SOURCES alloc_counter_test.cpp LIBS velest_platform velest_alloc_counter)
