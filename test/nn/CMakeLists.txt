velest_add_test(test_nn_features LABELS unit SOURCES features_test.cpp LIBS velest_nn)
velest_add_test(test_nn_weights LABELS unit SOURCES weights_test.cpp LIBS velest_nn)
velest_add_test(test_nn_feature_file LABELS unit SOURCES feature_file_test.cpp LIBS velest_nn)
velest_add_test(test_nn_gru_golden LABELS unit SOURCES gru_golden_test.cpp LIBS velest_nn velest_alloc_counter)
velest_add_test(test_nn_gru_fixed LABELS unit SOURCES gru_fixed_test.cpp LIBS velest_nn velest_alloc_counter)
velest_add_test(test_nn_kernel LABELS unit SOURCES kernel_test.cpp LIBS velest_nn)
target_include_directories(test_nn_kernel PRIVATE ${PROJECT_SOURCE_DIR}/nn/bench)  # gru_models.hpp

# The training pipeline end to end (Python + torch, host only): trains a few
# epochs on synthetic drives, exports, and checks the C++ loader reproduces
# PyTorch. See tools/train/smoke_test.py.
if(NOT CMAKE_CROSSCOMPILING AND TARGET velest-nn AND EXISTS /usr/bin/python3)
  add_test(NAME test_nn_train_smoke
           COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/train/smoke_test.py $<TARGET_FILE:velest-nn>)
  set_tests_properties(test_nn_train_smoke PROPERTIES LABELS "integration;slow" TIMEOUT 600
    ENVIRONMENT "MALLOC_MMAP_THRESHOLD_=4294967296;MALLOC_TRIM_THRESHOLD_=4294967296;OPENBLAS_NUM_THREADS=1")
  # The training GRU's hand-written backward pass against autograd and nn.GRU (a few seconds).
  add_test(NAME test_nn_train_model COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/train/test_model.py)
  set_tests_properties(test_nn_train_model PROPERTIES LABELS "unit" TIMEOUT 120 ENVIRONMENT "OPENBLAS_NUM_THREADS=1")
  # train.py --augment-mirror: the mirror image of a window (lateral signals negated, left and right
  # swapped) in normalised units, an involution, and input ranges that cover it (~5 s).
  add_test(NAME test_nn_train_mirror COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/train/test_mirror.py)
  set_tests_properties(test_nn_train_mirror PROPERTIES LABELS "unit" TIMEOUT 120 ENVIRONMENT "OPENBLAS_NUM_THREADS=1")
  # variance_probe.py: heads fitted to known variance functions rank errors as those do, the calibration
  # factor and the scores, and a small network's run over synthetic drives (~3 s).
  add_test(NAME test_nn_variance_probe COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/train/test_variance_probe.py)
  set_tests_properties(test_nn_variance_probe PROPERTIES LABELS "unit" TIMEOUT 120 ENVIRONMENT "OPENBLAS_NUM_THREADS=1")
  # train.py --max-minutes: a wall-time limit stops between epochs and exports the best one (~15 s).
  add_test(NAME test_nn_train_max_minutes COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/train/test_max_minutes.py)
  set_tests_properties(test_nn_train_max_minutes PROPERTIES LABELS "integration" TIMEOUT 300
    ENVIRONMENT "OPENBLAS_NUM_THREADS=1")
  # train.py under torchrun, 2 local processes (DistributedDataParallel, gloo): the loss curve of one
  # process at the same global batch within 1e-5 relative (~45 s).
  add_test(NAME test_nn_train_distributed COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/train/test_distributed.py)
  set_tests_properties(test_nn_train_distributed PROPERTIES LABELS "integration;slow" TIMEOUT 600)
  # A network on velocity sensors: train.py on the paper's 13 inputs plus gnss_vx, gnss_vy, and velest
  # replay runs the 15-input model on the sample drive (~20 s).
  if(TARGET velest)
    add_test(NAME test_nn_train_velocity_inputs
      COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/train/test_velocity_inputs.py $<TARGET_FILE:velest>
              ${PROJECT_SOURCE_DIR})
    set_tests_properties(test_nn_train_velocity_inputs PROPERTIES LABELS "integration" TIMEOUT 300
      ENVIRONMENT "OPENBLAS_NUM_THREADS=1")
  endif()
  # Reserved (held-out, benchmark) drives: velest-sim drive refuses their seeds without --heldout, marks
  # them reserved, velest-features carries the mark, train.py refuses them (--data and --val) (~5 s).
  if(TARGET velest-sim AND TARGET velest-features)
    add_test(NAME test_nn_train_refuses_reserved
      COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/train/test_reserved.py $<TARGET_FILE:velest-sim>
              $<TARGET_FILE:velest-features>)
    set_tests_properties(test_nn_train_refuses_reserved PROPERTIES LABELS "integration" TIMEOUT 120
      ENVIRONMENT "OPENBLAS_NUM_THREADS=1")
  endif()
  # The training tools' modules import each other without a cycle.
  add_test(NAME test_nn_train_imports COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/train/test_imports.py)
  set_tests_properties(test_nn_train_imports PROPERTIES LABELS "unit" TIMEOUT 60)
endif()

# libFuzzer targets: the .vnn loader and the .vfeat decoder (the fuzz preset, .ci/fuzz.sh).
velest_add_fuzzer(fuzz_weights SOURCES fuzz/fuzz_weights.cpp LIBS velest_nn)
velest_add_fuzzer(fuzz_feature_file SOURCES fuzz/fuzz_feature_file.cpp LIBS velest_nn)
