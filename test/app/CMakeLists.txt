velest_add_test(test_config_reader LABELS unit SOURCES config_reader_test.cpp LIBS velest_app)
velest_add_test(test_frontend LABELS unit SOURCES frontend_test.cpp LIBS velest_app velest_alloc_counter)
velest_add_test(test_network_inputs LABELS unit SOURCES network_inputs_test.cpp LIBS velest_app velest_alloc_counter)
velest_add_test(test_pipeline LABELS integration SOURCES pipeline_test.cpp LIBS velest_app velest_test_sample velest_alloc_counter)
# (about 25 replays of the sample drive: 2 s in release, minutes under the debug-asan preset)
velest_add_test(test_fusion LABELS integration SOURCES fusion_test.cpp LIBS velest_app velest_test_sample velest_alloc_counter
  TIMEOUT 900)

velest_add_test(test_can_layouts LABELS unit SOURCES can_layouts_test.cpp LIBS velest_app)

# The README's bench test on the kernel's CAN stack (label vcan: run inside
# user-mode-linux by test/socketcan's socketcan_uml, or as root where vcan0 exists).
if(NOT CMAKE_CROSSCOMPILING)
  add_test(NAME app_vcan_bench
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/vcan_bench.sh $<TARGET_FILE:velest> ${PROJECT_SOURCE_DIR}/test/data/sim/sample.log
            ${CMAKE_CURRENT_BINARY_DIR}/vcan_bench)
  set_tests_properties(app_vcan_bench PROPERTIES LABELS "socketcan;vcan;integration" TIMEOUT 240 RUN_SERIAL TRUE)
  # The same with vcan0 down for a second mid-drive: velest keeps running, counts the outage,
  # flags the silent sensors in its diagnostics and recovers.
  add_test(NAME app_vcan_outage
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/vcan_bench.sh $<TARGET_FILE:velest> ${PROJECT_SOURCE_DIR}/test/data/sim/sample.log
            ${CMAKE_CURRENT_BINARY_DIR}/vcan_outage outage)
  set_tests_properties(app_vcan_outage PROPERTIES LABELS "socketcan;vcan;integration" TIMEOUT 240 RUN_SERIAL TRUE)
endif()
# The bench test's judgement of velest's diagnostics on synthetic captures (late cycles, a wrong flag).
if(NOT CMAKE_CROSSCOMPILING AND EXISTS /usr/bin/python3)
  add_test(NAME app_compare_estimates COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/compare_estimates_test.py)
  set_tests_properties(app_compare_estimates PROPERTIES LABELS "unit" TIMEOUT 120)
endif()
# velest replay on hostile logs and files (a frame in the year 2100, an hour's gap, a reversed
# log, a CAN FD log, a directory for weights): bounded output, one clear report each.
if(NOT CMAKE_CROSSCOMPILING)
  add_test(NAME app_hostile_logs
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/hostile_logs.sh $<TARGET_FILE:velest> ${PROJECT_SOURCE_DIR}/test/data/sim/sample.log
            ${CMAKE_CURRENT_BINARY_DIR}/hostile_logs)
  set_tests_properties(app_hostile_logs PROPERTIES LABELS "integration" TIMEOUT 300
    ENVIRONMENT "VELEST_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endif()
velest_add_test(test_ring_feed LABELS unit SOURCES ring_feed_test.cpp LIBS velest_app velest_alloc_counter)
velest_add_test(test_rx_loop_threads LABELS "integration;threads" SOURCES rx_loop_threads_test.cpp LIBS velest_app)
velest_add_test(test_log_time LABELS unit SOURCES log_time_test.cpp LIBS velest_app)
velest_add_test(test_fixed_format LABELS unit SOURCES fixed_format_test.cpp LIBS velest_app)
# The default MKF through all inverters silent for 5 s, every stream silent for 5 s and an hour's gap in
# the log (velest-sim drives, velest replay --output mkf): no state flagged valid with an error above 3
# of its standard deviations, every state valid again within 1 s of the sensors' return. The simulator's
# drives are the x86-64 reference (test/sim/CMakeLists.txt), so this runs on the host only.
if(NOT CMAKE_CROSSCOMPILING AND TARGET velest-sim AND EXISTS /usr/bin/python3)
  add_test(NAME app_mkf_faults COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/mkf_faults_test.py
    $<TARGET_FILE:velest-sim> $<TARGET_FILE:velest> ${CMAKE_CURRENT_BINARY_DIR}/mkf_faults)
  set_tests_properties(app_mkf_faults PROPERTIES LABELS "integration" TIMEOUT 300)
endif()

# The default MKF on gravel at the limit (velest-sim drive, velest replay --output mkf): the shipped
# configuration's vx and vy beat the same file without the wheels' slip-angle noise term.
if(NOT CMAKE_CROSSCOMPILING AND TARGET velest-sim AND EXISTS /usr/bin/python3)
  add_test(NAME app_mkf_slip_angle COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/mkf_slip_angle_test.py
    $<TARGET_FILE:velest-sim> $<TARGET_FILE:velest> ${PROJECT_SOURCE_DIR}/app/config/fs-car.toml
    ${CMAKE_CURRENT_BINARY_DIR}/mkf_slip_angle)
  set_tests_properties(app_mkf_slip_angle PROPERTIES LABELS "integration" TIMEOUT 300)
endif()

# A car without wheel speeds: the sample drive without its inverter frames. The MKF sends the yaw rate,
# ax and ay valid from the IMUs, and never vx or vy valid with an error above 3 std.
if(NOT CMAKE_CROSSCOMPILING AND EXISTS /usr/bin/python3)
  add_test(NAME app_no_wheel_speeds COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/no_wheels_test.py
    $<TARGET_FILE:velest> ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/no_wheels)
  set_tests_properties(app_no_wheel_speeds PROPERTIES LABELS "integration" TIMEOUT 120)
endif()
# A frozen steering sensor (velest-sim's freeze:steering): found by the MKF's freeze test, the angle and the
# network's steering input left out, vy not valid; the clean twin unchanged.
if(TARGET velest-sim AND NOT CMAKE_CROSSCOMPILING AND EXISTS /usr/bin/python3)
  add_test(NAME app_steering_freeze COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/steering_freeze_test.py
    $<TARGET_FILE:velest> $<TARGET_FILE:velest-sim> ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/steering_freeze)
  set_tests_properties(app_steering_freeze PROPERTIES LABELS "integration" TIMEOUT 120)
endif()

# libFuzzer targets: the TOML configuration and replay's --cycles-at file (the fuzz preset, .ci/fuzz.sh).
velest_add_fuzzer(fuzz_config SOURCES fuzz/fuzz_config.cpp LIBS velest_app)
velest_add_fuzzer(fuzz_cycles_at SOURCES fuzz/fuzz_cycles_at.cpp LIBS velest_app)
