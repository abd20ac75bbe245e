# velest-import (tools/import): mapping and CSV error paths, the round trip
# sim drive -> team CSV -> import -> identical features, and a reduced model
# (one IMU, wheel speeds, steering -> vx, vy at 100 Hz) run by the app.
if(TARGET velest_import)
  velest_add_test(test_import_mapping LABELS unit SOURCES mapping_test.cpp LIBS velest_import)
  velest_add_test(test_import_csv LABELS unit SOURCES csv_import_test.cpp LIBS velest_import)
  velest_add_test(test_import_reduced_model LABELS integration SOURCES reduced_model_test.cpp LIBS velest_import)
  # Runs the velest-features binary: host only.
  if(NOT CMAKE_CROSSCOMPILING)
    velest_add_test(test_import_roundtrip LABELS integration SOURCES roundtrip_test.cpp LIBS velest_import)
    add_dependencies(test_import_roundtrip velest-features)
  endif()
endif()
