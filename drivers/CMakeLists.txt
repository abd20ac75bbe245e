# drivers: the car's CAN database (velest.dbc) and everything that speaks CAN:
# codecs derived from the DBC (tools/dbcgen generates velest_db.hpp and
# src/velest_db_layout.cpp), the SocketCAN driver, candump logs, the lock-free
# ring. Knows nothing of estimation.
velest_module(drivers STATIC
  src/can_layout.cpp
  src/codec.cpp
  src/velest_db_layout.cpp
  src/candump.cpp
  src/socketcan.cpp
  src/can_receiver.cpp
  src/dbc_loader.cpp)
find_package(Threads REQUIRED)
target_link_libraries(velest_drivers PUBLIC Threads::Threads)
target_link_libraries(velest_drivers PUBLIC velest_platform)

# Benchmarks (bench preset): decode, encode, ring push/pop, candump lines.
velest_add_benchmark(bench_drivers SOURCES bench/bench_drivers.cpp LIBS velest_drivers)
