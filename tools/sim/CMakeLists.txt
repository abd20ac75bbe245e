# tools/sim: the vehicle simulator (velest_sim library) and the velest-sim
# command (single drives, tracks, the standard dataset, calibration figures).
velest_module(sim STATIC
  src/tyre.cpp
  src/vehicle.cpp
  src/track.cpp
  src/driver.cpp
  src/sensors.cpp
  src/drive.cpp
  src/calibration.cpp
  src/dataset.cpp
  src/variation.cpp
  src/benchmark.cpp
  src/files.cpp)
# Deterministic numerics: no fast-math, no FP contraction (byte-identical datasets).
target_link_libraries(velest_sim PRIVATE velest_numerics)
# The CAN log goes through the drivers' codecs and candump writer (drivers/velest.dbc).
target_sources(velest_sim PRIVATE src/can_log.cpp)
target_link_libraries(velest_sim PUBLIC velest_drivers)

add_executable(velest-sim src/main.cpp)
target_link_libraries(velest-sim PRIVATE velest_sim velest_warnings)

velest_add_benchmark(bench_sim SOURCES bench/bench_sim.cpp LIBS velest_sim)
