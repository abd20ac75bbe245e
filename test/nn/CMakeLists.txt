velest_add_test(test_nn_features LABELS unit SOURCES features_test.cpp LIBS velest_nn)
velest_add_test(test_nn_weights LABELS unit SOURCES weights_test.cpp LIBS velest_nn)
velest_add_test(test_nn_feature_file LABELS unit SOURCES feature_file_test.cpp LIBS velest_nn)
velest_add_test(test_nn_gru_golden LABELS unit SOURCES gru_golden_test.cpp LIBS velest_nn velest_alloc_counter)
