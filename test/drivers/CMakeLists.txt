# drivers: codecs, the DBC consistency checks, candump logs, the SPSC ring.
velest_add_test(test_drivers_codec LABELS unit
  SOURCES codec_test.cpp
  LIBS velest_drivers velest_alloc_counter)
velest_add_test(test_drivers_candump LABELS unit
  SOURCES candump_test.cpp
  LIBS velest_drivers velest_alloc_counter)

if(NOT CMAKE_CROSSCOMPILING)
  # The committed generated files must be what tools/dbcgen makes of drivers/velest.dbc.
  find_program(VELEST_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
  if(NOT VELEST_PYTHON3)
    find_program(VELEST_PYTHON3 python3 REQUIRED)
  endif()
  add_test(NAME dbcgen_check
    COMMAND ${VELEST_PYTHON3} ${PROJECT_SOURCE_DIR}/tools/dbcgen/dbcgen.py --check
            --dbc ${PROJECT_SOURCE_DIR}/drivers/velest.dbc --out-dir ${PROJECT_SOURCE_DIR}/drivers)
  set_tests_properties(dbcgen_check PROPERTIES LABELS unit TIMEOUT 60)
endif()

velest_add_test(test_drivers_spsc_ring LABELS "unit;threads"
  SOURCES spsc_ring_test.cpp
  LIBS velest_drivers velest_alloc_counter)
velest_add_test(test_drivers_replay LABELS unit
  SOURCES replay_test.cpp
  LIBS velest_drivers)
velest_add_test(test_drivers_dbc_loader LABELS unit
  SOURCES dbc_loader_test.cpp
  LIBS velest_drivers)

# libFuzzer targets (the fuzz preset; .ci/fuzz.sh runs them on fuzz/corpus/<name>/).
velest_add_fuzzer(fuzz_candump SOURCES fuzz/fuzz_candump.cpp LIBS velest_drivers)
velest_add_fuzzer(fuzz_decode SOURCES fuzz/fuzz_decode.cpp LIBS velest_drivers)
velest_add_fuzzer(fuzz_dbc SOURCES fuzz/fuzz_dbc.cpp LIBS velest_drivers)
