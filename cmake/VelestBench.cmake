# Google Benchmark programs. Built for native builds only (Debian ships
# libbenchmark for the host architecture); they are not tests: run them by hand
# or with tools/bench.sh, which also counts instructions with callgrind.
if(VELEST_BUILD_BENCHMARKS AND NOT CMAKE_CROSSCOMPILING)
  find_package(benchmark QUIET)
endif()

# velest_add_benchmark(<name> SOURCES <src>... [LIBS <lib>...])
function(velest_add_benchmark name)
  if(NOT TARGET benchmark::benchmark)
    return()
  endif()
  cmake_parse_arguments(B "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${B_SOURCES})
  target_link_libraries(${name} PRIVATE ${B_LIBS} benchmark::benchmark velest_warnings)
  set_property(GLOBAL APPEND PROPERTY VELEST_BENCHMARKS ${name})
endfunction()
