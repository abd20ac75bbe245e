# platform: what velest needs from the operating system and the run-time
# environment: the real-time marker, the allocation guard, RT thread set-up,
# the periodic clock, timing telemetry, graceful stop and the systemd
# watchdog. Knows nothing of CAN or estimation.
velest_module(platform STATIC
  src/alloc_counter_weak.cpp
  src/clock.cpp
  src/telemetry.cpp
  src/signals.cpp
  src/rt_setup.cpp
  src/sd_notify.cpp
  src/latency_histfile.cpp
  src/read_file.cpp)
find_package(Threads REQUIRED)
target_link_libraries(velest_platform PUBLIC Threads::Threads)

# Link into tests (and guarded builds) to count allocations per thread.
# An object library, so its operator new replacements are always linked in.
add_library(velest_alloc_counter OBJECT src/alloc_counter.cpp)
add_library(velest::alloc_counter ALIAS velest_alloc_counter)
target_link_libraries(velest_alloc_counter PUBLIC velest_platform PRIVATE velest_warnings)
add_subdirectory(bench)
