# The offline tools against the app they serve. Runs the tool binaries: host only.
if(NOT CMAKE_CROSSCOMPILING AND TARGET velest-features)
  velest_add_test(test_features_match_app LABELS integration SOURCES features_match_app_test.cpp LIBS velest_app)
  add_dependencies(test_features_match_app velest-features)
endif()
