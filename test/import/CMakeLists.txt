# velest-import (tools/import): mapping and CSV error paths, the round trip
# sim drive -> team CSV -> import -> identical features, and a reduced model
# (one IMU, wheel speeds, steering -> vx, vy at 100 Hz) run by the app.
if(TARGET velest_import)
  velest_add_test(test_import_mapping LABELS unit SOURCES mapping_test.cpp LIBS velest_import)
  velest_add_test(test_import_csv LABELS unit SOURCES csv_import_test.cpp LIBS velest_import)
  velest_add_test(test_import_reduced_model LABELS integration SOURCES reduced_model_test.cpp LIBS velest_import velest_test_sample)
  # Runs the velest-features binary: host only.
  if(NOT CMAKE_CROSSCOMPILING)
    velest_add_test(test_import_roundtrip LABELS integration SOURCES roundtrip_test.cpp LIBS velest_import)
    add_dependencies(test_import_roundtrip velest-features)
  endif()
endif()
# `velest-import --help` (or -h after a command): the usage on stdout, exit 0.
if(NOT CMAKE_CROSSCOMPILING AND TARGET velest-import)
  add_test(NAME test_import_help
    COMMAND sh -c "\"$0\" --help | grep -q '^usage: velest-import csv' && \"$0\" csv -h | grep -q 'velest-import export'"
            $<TARGET_FILE:velest-import>)
  set_tests_properties(test_import_help PROPERTIES LABELS unit TIMEOUT 30)
endif()
# A velest-can-1.0 log converted by velest-import candump with drivers/legacy/velest-can-1.0.dbc
# is byte for byte the sample drive in today's layout.
# Read as today's layout, velest-import and velest-features refuse it.
if(NOT CMAKE_CROSSCOMPILING AND TARGET velest-import AND TARGET velest-features)
  add_test(NAME test_import_legacy_layout
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/legacy_layout.sh $<TARGET_FILE:velest-import> ${CMAKE_CURRENT_BINARY_DIR}/legacy_layout
            $<TARGET_FILE:velest-features>)
  set_tests_properties(test_import_legacy_layout PROPERTIES LABELS integration TIMEOUT 60)
endif()
# --out into a folder that does not exist: candump and export make it; under a file, one line names it.
if(NOT CMAKE_CROSSCOMPILING AND TARGET velest-import)
  add_test(NAME test_import_out_dir
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/out_dir.sh $<TARGET_FILE:velest-import> ${CMAKE_CURRENT_BINARY_DIR}/out_dir)
  set_tests_properties(test_import_out_dir PROPERTIES LABELS unit TIMEOUT 60)
endif()
# The worked example (tools/import/README.md) with a 3-epoch budget: import, splits, training, replay, table.
# Release host builds only (its C++ tools are covered under the sanitizers by the tests above).
if(NOT CMAKE_CROSSCOMPILING AND NOT VELEST_SANITIZE AND EXISTS /usr/bin/python3)
  add_test(NAME test_import_example
    COMMAND ${PROJECT_SOURCE_DIR}/tools/import/example.sh ${PROJECT_BINARY_DIR} ${PROJECT_BINARY_DIR}/test-import-example 3)
  set_tests_properties(test_import_example PROPERTIES LABELS "integration;slow" TIMEOUT 900)
endif()
# Training targets from the reference pipeline over a team's own velocity sensors (target = "pipeline").
if(NOT CMAKE_CROSSCOMPILING AND EXISTS /usr/bin/python3 AND TARGET velest-import)
  add_test(NAME test_import_pipeline_targets
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/pipeline_targets.sh ${PROJECT_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR}/pipeline_targets)
  set_tests_properties(test_import_pipeline_targets PROPERTIES LABELS integration TIMEOUT 120)
endif()

# libFuzzer targets: the mapping file, the CSV reader and the unit table (the fuzz preset, .ci/fuzz.sh).
if(TARGET velest_import)
  velest_add_fuzzer(fuzz_import_mapping SOURCES fuzz/fuzz_import_mapping.cpp LIBS velest_import)
  velest_add_fuzzer(fuzz_import_csv SOURCES fuzz/fuzz_import_csv.cpp LIBS velest_import velest_test_paths)
  velest_add_fuzzer(fuzz_import_units SOURCES fuzz/fuzz_import_units.cpp LIBS velest_import)
endif()
