# velest-tyre-fit: the single-track MKF's tyre parameters from drives with a reference.
add_executable(velest-tyre-fit src/main.cpp)
target_link_libraries(velest-tyre-fit PRIVATE velest_app velest_warnings velest_numerics)
target_compile_definitions(velest-tyre-fit PRIVATE VELEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
