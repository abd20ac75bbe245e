# app: the velest executable and the library that wires drivers, estimation and
# nn together (configuration, the per-cycle pipeline). The tools that must
# build exactly what the app builds (feature extraction, evaluation) link
# velest_app too.
configure_file(version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/include/velest/app/version.hpp @ONLY)

velest_module(app STATIC src/config_reader.cpp src/car.cpp src/frontend.cpp src/estimator.cpp src/app_config.cpp src/outputs.cpp src/pipeline.cpp src/startup.cpp src/can_layouts.cpp src/log_time.cpp
  src/fixed_format.cpp)
target_compile_definitions(velest_app PRIVATE VELEST_DEFAULT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_include_directories(velest_app PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/include>)
target_link_libraries(velest_app PUBLIC velest_drivers velest_estimation velest_nn velest_platform
  PRIVATE velest::toml)

add_executable(velest src/main.cpp src/replay.cpp src/run.cpp)
target_link_libraries(velest PRIVATE velest_app velest_warnings)
include(GNUInstallDirs)
install(TARGETS velest RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES config/fs-car.toml DESTINATION ${CMAKE_INSTALL_SYSCONFDIR}/velest RENAME car.toml)
configure_file(systemd/velest.service.in ${CMAKE_CURRENT_BINARY_DIR}/velest@.service @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/velest@.service DESTINATION ${CMAKE_INSTALL_LIBDIR}/systemd/system)
install(FILES ${PROJECT_SOURCE_DIR}/README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})

# `cmake --build --preset demo` (the README's first command) runs the main job:
# tools/demo.sh simulates a drive, replays it through velest and evaluates it.
add_custom_target(demo COMMAND ${PROJECT_SOURCE_DIR}/tools/demo.sh ${PROJECT_BINARY_DIR} ${PROJECT_BINARY_DIR}/demo
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} USES_TERMINAL COMMENT "velest demo")
add_dependencies(demo velest velest-sim velest-eval-run)

# bench_cycle: the whole cycle's time (Google Benchmark, native builds); count_cycle: its instructions
# (callgrind, or qemu-user in the ARM builds, where there is no benchmark library). bench/cycle_loop.hpp.
velest_add_benchmark(bench_cycle SOURCES bench/bench_cycle.cpp LIBS velest_app)
if(TARGET bench_cycle)
  target_compile_definitions(bench_cycle PRIVATE VELEST_BENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
add_executable(count_cycle bench/count_cycle.cpp)
target_link_libraries(count_cycle PRIVATE velest_app velest_warnings)
target_compile_definitions(count_cycle PRIVATE VELEST_BENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
