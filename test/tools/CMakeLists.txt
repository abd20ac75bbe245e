# The offline tools against the app they serve. Runs the tool binaries: host only.
if(NOT CMAKE_CROSSCOMPILING AND TARGET velest-features)
  velest_add_test(test_features_match_app LABELS integration SOURCES features_match_app_test.cpp LIBS velest_app)
  add_dependencies(test_features_match_app velest-features)
endif()

# libFuzzer target: the truth / target CSV readers (velest-features, velest-eval-run) (the fuzz preset).
if(TARGET velest_grid_csv AND TARGET velest_eval)
  velest_add_fuzzer(fuzz_truth_csv SOURCES fuzz/fuzz_truth_csv.cpp LIBS velest_grid_csv velest_eval velest_test_paths)
endif()
