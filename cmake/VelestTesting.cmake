# Test helpers. Every test binary is one ctest test with labels, so that
# `ctest -L unit`, `-L integration`, `-L socketcan`, `-L slow` select groups.
# Under a cross build, CMAKE_CROSSCOMPILING_EMULATOR (qemu-user) runs them.

if(CMAKE_CROSSCOMPILING)
  # Debian ships GoogleTest sources; build them for the target architecture.
  set(INSTALL_GTEST OFF CACHE BOOL "" FORCE)
  add_subdirectory(/usr/src/googletest ${CMAKE_BINARY_DIR}/_googletest EXCLUDE_FROM_ALL)
else()
  find_package(GTest REQUIRED)
endif()

# velest_add_test(<name> LABELS <l>... SOURCES <src>... [LIBS <lib>...] [TIMEOUT <s>])
function(velest_add_test name)
  cmake_parse_arguments(T "" "TIMEOUT" "LABELS;SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gmock GTest::gtest_main velest_warnings velest_test_paths)
  add_test(NAME ${name} COMMAND ${name} --gtest_color=no)
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 300)
  endif()
  set_tests_properties(${name} PROPERTIES LABELS "${T_LABELS}" TIMEOUT ${T_TIMEOUT}
    ENVIRONMENT "VELEST_SOURCE_DIR=${PROJECT_SOURCE_DIR};VELEST_BINARY_DIR=${PROJECT_BINARY_DIR}")
endfunction()

# velest_add_fuzzer(<name> SOURCES <src>... [LIBS <lib>...]): a libFuzzer
# target (VELEST_FUZZ builds only), part of the `fuzzers` target. Its seed
# corpus is committed next to the source, in fuzz/corpus/<name>/; .ci/fuzz.sh
# runs every target on a copy of it.
if(VELEST_FUZZ AND NOT TARGET fuzzers)
  add_custom_target(fuzzers)
endif()
function(velest_add_fuzzer name)
  if(NOT VELEST_FUZZ)
    return()
  endif()
  cmake_parse_arguments(F "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${F_SOURCES})
  target_link_libraries(${name} PRIVATE ${F_LIBS})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  add_dependencies(fuzzers ${name})
endfunction()
