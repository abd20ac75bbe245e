add_library(velest_estimation_testkit STATIC synthetic_drive.cpp)
target_link_libraries(velest_estimation_testkit PUBLIC velest_estimation PRIVATE velest_warnings velest_numerics)

velest_add_test(test_zoh LABELS unit SOURCES zoh_test.cpp LIBS velest_estimation velest_alloc_counter)
velest_add_test(test_kalman_updates LABELS unit SOURCES kalman_test.cpp LIBS velest_estimation velest_numerics)
velest_add_test(test_mkf_model LABELS unit SOURCES mkf_model_test.cpp LIBS velest_estimation velest_numerics)
velest_add_test(test_pair_math LABELS unit SOURCES pair_math_test.cpp LIBS velest_estimation velest_numerics)
velest_add_test(test_wheel_radius LABELS unit SOURCES wheel_radius_test.cpp LIBS velest_estimation)
velest_add_test(test_steering_offset LABELS unit SOURCES steering_offset_test.cpp LIBS velest_estimation)
velest_add_test(test_mkf LABELS unit SOURCES mkf_test.cpp
  LIBS velest_estimation_testkit velest_estimation velest_alloc_counter velest_numerics)

# tools/eval's runner (needs the CAN layer and the app's configuration reader).
if(TARGET velest_eval)
  velest_add_test(test_eval_runner LABELS integration SOURCES eval_runner_test.cpp
    LIBS velest_eval velest_estimation_testkit velest_numerics)
endif()
# tools/eval/velest_eval.py on the drive that test_eval_runner writes (host only: Debian's python3 + numpy + matplotlib).
if(TARGET velest-eval-run AND NOT CMAKE_CROSSCOMPILING AND EXISTS /usr/bin/python3)
  add_test(NAME test_eval_script COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/eval_script_test.py
    $<TARGET_FILE:velest-eval-run> ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/test-eval)
  set_tests_properties(test_eval_runner PROPERTIES FIXTURES_SETUP eval_synthetic)
  set_tests_properties(test_eval_script PROPERTIES LABELS integration FIXTURES_REQUIRED eval_synthetic TIMEOUT 120)
endif()
# velest_eval.py on time-range splits: one manifest per split config (--manifest), the warm-up at each range's start.
if(NOT CMAKE_CROSSCOMPILING AND EXISTS /usr/bin/python3)
  add_test(NAME test_eval_ranges COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/eval_ranges_test.py)
  set_tests_properties(test_eval_ranges PROPERTIES LABELS unit TIMEOUT 60)
endif()
# velest_eval.py benchmark: per-group scores of a synthetic benchmark folder with known errors.
if(NOT CMAKE_CROSSCOMPILING AND EXISTS /usr/bin/python3)
  add_test(NAME test_eval_benchmark COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/eval_benchmark_test.py)
  set_tests_properties(test_eval_benchmark PROPERTIES LABELS unit TIMEOUT 60)
endif()
# velest_eval.py's calibration figures (coverage, by predicted std, ENCE) on drives with known errors and stds.
if(NOT CMAKE_CROSSCOMPILING AND EXISTS /usr/bin/python3)
  add_test(NAME test_eval_calibration COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/eval_calibration_test.py)
  set_tests_properties(test_eval_calibration PROPERTIES LABELS unit TIMEOUT 60)
endif()
# fusion_drives.py's headroom (correlation, best constant blend, independent errors) on errors of known statistics.
if(NOT CMAKE_CROSSCOMPILING AND EXISTS /usr/bin/python3)
  add_test(NAME test_eval_headroom COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/eval_headroom_test.py)
  set_tests_properties(test_eval_headroom PROPERTIES LABELS unit TIMEOUT 60)
endif()
# [mkf] model = "paper" stays the paper's filter bit for bit (host only: the golden is x86-64 libm's).
if(TARGET velest-eval-run AND NOT CMAKE_CROSSCOMPILING)
  add_test(NAME test_paper_mkf COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/paper_mkf_test.sh
    $<TARGET_FILE:velest-eval-run> ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/test-paper-mkf)
  set_tests_properties(test_paper_mkf PROPERTIES LABELS "integration" TIMEOUT 120)
endif()

# The single-track MKF's grip state follows the surface and keeps a gravel launch's vx (velest-sim drives).
if(TARGET velest-eval-run AND TARGET velest-sim AND NOT CMAKE_CROSSCOMPILING AND EXISTS /usr/bin/python3)
  add_test(NAME test_mkf_grip COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/mkf_grip_test.py
    $<TARGET_FILE:velest-sim> $<TARGET_FILE:velest-eval-run> ${PROJECT_SOURCE_DIR}/app/config/fs-car.toml
    ${PROJECT_BINARY_DIR}/test-mkf-grip)
  set_tests_properties(test_mkf_grip PROPERTIES LABELS "integration" TIMEOUT 300)
  # ... and learns a randomised car's relative wheel radii, which then no longer pass for slip.
  add_test(NAME test_mkf_wheel_radius COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/mkf_wheel_radius_test.py
    $<TARGET_FILE:velest-sim> $<TARGET_FILE:velest-eval-run> ${PROJECT_SOURCE_DIR}/app/config/fs-car.toml
    ${PROJECT_BINARY_DIR}/test-mkf-wheel-radius)
  set_tests_properties(test_mkf_wheel_radius PROPERTIES LABELS "integration" TIMEOUT 300)
  # ... and learns a randomised car's steering offset, which then no longer passes for vy.
  add_test(NAME test_mkf_steering_offset COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/mkf_steering_offset_test.py
    $<TARGET_FILE:velest-sim> $<TARGET_FILE:velest-eval-run> ${PROJECT_SOURCE_DIR}/app/config/fs-car.toml
    ${PROJECT_BINARY_DIR}/test-mkf-steering-offset)
  set_tests_properties(test_mkf_steering_offset PROPERTIES LABELS "integration" TIMEOUT 300)
endif()

# velest-tyre-fit recovers the simulator's tyre from the sample drive and a gravel drive's grip (host only:
# the simulator's drives are the x86-64 reference).
if(TARGET velest-tyre-fit AND TARGET velest-sim AND TARGET velest-features AND NOT CMAKE_CROSSCOMPILING)
  add_test(NAME test_tyre_fit COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/tyre_fit_test.sh $<TARGET_FILE:velest-sim>
    $<TARGET_FILE:velest-features> $<TARGET_FILE:velest-tyre-fit> ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/test-tyre-fit)
  set_tests_properties(test_tyre_fit PROPERTIES LABELS "integration" TIMEOUT 120)
endif()
