# tools/eval: the estimator runner (candump log -> MKF estimates CSV), the
# reference-target pipeline and the evaluation (Table III, plots; Python).
add_library(velest_eval STATIC src/eval_runner.cpp)
target_include_directories(velest_eval PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(velest_eval PUBLIC velest_estimation velest_drivers velest_app PRIVATE velest_warnings)

add_executable(velest-eval-run src/main.cpp)
target_compile_definitions(velest-eval-run PRIVATE VELEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(velest-eval-run PRIVATE velest_eval velest_warnings)
