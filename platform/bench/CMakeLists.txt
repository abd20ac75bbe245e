# velest-loop-latency: wake-up latency of the periodic loop, for the
# comparison with cyclictest (tools/bench/loop-latency-vs-cyclictest.sh).
add_executable(velest-loop-latency loop_latency.cpp)
target_link_libraries(velest-loop-latency PRIVATE velest_platform velest_warnings)

# bench_platform: clock, timer, telemetry costs (bench preset).
velest_add_benchmark(bench_platform SOURCES bench_platform.cpp LIBS velest_platform)
