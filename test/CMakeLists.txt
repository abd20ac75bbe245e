# One folder per module, one test file per feature. Labels:
#   unit         fast, pure tests of one module
#   integration  several modules together (replays, end-to-end)
#   socketcan    real kernel CAN: 'vcan' tests need a kernel with vcan, 'uml' runs them in user-mode-linux
#   slow         more than ~30 s; excluded from the cross (qemu) runs
#   threads      concurrent code; the tsan preset runs exactly these under ThreadSanitizer
# Where tests find the source and build trees (test/support/test_paths.hpp); linked into every test.
add_library(velest_test_paths STATIC support/test_paths.cpp)
target_compile_definitions(velest_test_paths PRIVATE VELEST_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  VELEST_TEST_BINARY_DIR="${PROJECT_BINARY_DIR}")
target_include_directories(velest_test_paths PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(velest_test_paths PRIVATE velest_warnings)
# The committed sample drive, read once (test/support/sample_drive.hpp), for the tests that replay it.
add_library(velest_test_sample STATIC support/sample_drive.cpp)
target_link_libraries(velest_test_sample PUBLIC velest_test_paths velest_drivers velest_estimation velest_grid_csv GTest::gtest
  PRIVATE velest_warnings)

foreach(dir platform drivers estimation nn sim tools app socketcan import)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
