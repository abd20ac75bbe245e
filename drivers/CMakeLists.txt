# drivers: the car's CAN database (velest.dbc) and everything that speaks CAN:
# codecs derived from the DBC, the SocketCAN driver, candump logs, the
# lock-free ring. Knows nothing of estimation.
velest_module(drivers INTERFACE)
target_link_libraries(velest_drivers INTERFACE velest_platform)
