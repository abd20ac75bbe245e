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
  src/files.cpp)
# Deterministic numerics: no fast-math, no FP contraction (byte-identical datasets).
target_link_libraries(velest_sim PRIVATE velest_numerics)
# The CAN log goes through the drivers' codecs and candump writer (drivers/velest.dbc).
if(TARGET velest_drivers AND EXISTS ${PROJECT_SOURCE_DIR}/drivers/include/velest/drivers/codec.hpp)
  target_sources(velest_sim PRIVATE src/can_log.cpp)
  target_link_libraries(velest_sim PUBLIC velest_drivers)
  target_compile_definitions(velest_sim PRIVATE VELEST_SIM_HAVE_CAN=1)
else()
  target_compile_definitions(velest_sim PRIVATE VELEST_SIM_HAVE_CAN=0)
endif()

add_executable(velest-sim src/main.cpp)
target_link_libraries(velest-sim PRIVATE velest_sim velest_warnings)
