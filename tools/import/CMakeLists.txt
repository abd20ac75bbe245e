# velest-import: a team's CSV logs -> velest's dataset format (the simulator's
# drive files), through the drivers' encoder; and the inverse export that the
# worked example and the round-trip test use as a team's logger.
add_library(velest_import STATIC src/units.cpp src/importer.cpp src/exporter.cpp)
target_include_directories(velest_import PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(velest_import PUBLIC velest_app velest_drivers velest_nn velest_grid_csv
  PRIVATE velest::toml velest_warnings)

add_executable(velest-import src/main.cpp)
target_link_libraries(velest-import PRIVATE velest_import velest_warnings)
