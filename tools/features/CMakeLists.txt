# velest-features: candump log -> feature file, through the app's own input path.
add_library(velest_grid_csv STATIC src/grid_csv.cpp)
target_include_directories(velest_grid_csv PUBLIC src)
target_link_libraries(velest_grid_csv PRIVATE velest_warnings)

add_executable(velest-features src/main.cpp)
target_link_libraries(velest-features PRIVATE velest_app velest_grid_csv velest_warnings)
