# Tests of the vehicle simulator (tools/sim).
velest_add_test(test_sim_rng LABELS unit SOURCES rng_test.cpp LIBS velest_sim)
velest_add_test(test_sim_tyre LABELS unit SOURCES tyre_test.cpp LIBS velest_sim)
velest_add_test(test_sim_vehicle LABELS unit SOURCES vehicle_test.cpp LIBS velest_sim)
velest_add_test(test_sim_track LABELS unit SOURCES track_test.cpp LIBS velest_sim)
velest_add_test(test_sim_fs_rules_track LABELS unit SOURCES fs_rules_track_test.cpp LIBS velest_sim)
velest_add_test(test_sim_sensors LABELS unit SOURCES sensors_test.cpp LIBS velest_sim)
velest_add_test(test_sim_truth LABELS unit SOURCES truth_test.cpp LIBS velest_sim)
if(TARGET tomlplusplus::tomlplusplus)
  velest_add_test(test_sim_car_config LABELS unit SOURCES car_config_test.cpp LIBS velest_sim tomlplusplus::tomlplusplus)
endif()
# Randomised cars and sensors; the benchmark's plan and the reserved held-out seeds.
if(TARGET tomlplusplus::tomlplusplus)
  velest_add_test(test_sim_variation LABELS unit SOURCES variation_test.cpp LIBS velest_sim tomlplusplus::tomlplusplus)
endif()
velest_add_test(test_sim_benchmark LABELS unit SOURCES benchmark_test.cpp LIBS velest_sim)
if(NOT CMAKE_CROSSCOMPILING)
  # velest-sim dataset refuses a reserved seed with a message naming the reservation.
  add_test(NAME test_sim_dataset_refuses_reserved COMMAND velest-sim dataset --out reserved-refused --seed 9101)
  set_tests_properties(test_sim_dataset_refuses_reserved PROPERTIES LABELS "unit"
    PASS_REGULAR_EXPRESSION "dataset seed 9101 is reserved for velest's held-out drives and benchmark")
  # So does velest-sim drive (a benchmark seed here), unless --heldout says it is a held-out drive.
  add_test(NAME test_sim_drive_refuses_reserved
    COMMAND velest-sim drive --out reserved-refused/bench --seed 9150 --duration 1)
  set_tests_properties(test_sim_drive_refuses_reserved PROPERTIES LABELS "unit"
    PASS_REGULAR_EXPRESSION "drive bench's seed 9150 is reserved for velest's held-out drives and benchmark.*one of the benchmark's drive seeds")
endif()
velest_add_test(test_sim_can_log LABELS integration SOURCES can_log_test.cpp LIBS velest_sim velest_drivers)
# Generates the whole standard dataset twice (determinism, Table I composition).
velest_add_test(test_sim_dataset LABELS slow SOURCES dataset_test.cpp LIBS velest_sim TIMEOUT 600)
# The calibration figures and the committed sample drive are the x86-64
# reference: the limit driver is chaotic, so the last-bit differences of
# another architecture's libm grow into a different drive (measured under
# qemu-aarch64: rear sideslip 7.9 instead of 9.6 deg, the sample diverging by
# 9 m/s). The simulator is an off-car tool; its figures are checked on the host.
if(NOT CMAKE_CROSSCOMPILING)
  velest_add_test(test_sim_calibration LABELS unit SOURCES calibration_test.cpp LIBS velest_sim)
  velest_add_test(test_sim_sample LABELS unit SOURCES sample_test.cpp LIBS velest_sim)
  # The driver's technique: trail braking, corner-exit power oversteer, hairpins (chaotic like the
  # calibration: its thresholds are the host's figures).
  velest_add_test(test_sim_driver LABELS unit SOURCES driver_test.cpp LIBS velest_sim)
endif()

# libFuzzer target: the simulator's track CSV (the fuzz preset, .ci/fuzz.sh).
velest_add_fuzzer(fuzz_track_csv SOURCES fuzz/fuzz_track_csv.cpp LIBS velest_sim velest_test_paths)
