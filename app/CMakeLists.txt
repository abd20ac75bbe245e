# app: the velest executable. Wires drivers, estimation and nn together.
configure_file(version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/include/velest/app/version.hpp @ONLY)
add_executable(velest src/main.cpp)
target_include_directories(velest PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/include )
target_link_libraries(velest PRIVATE velest_drivers velest_estimation velest_nn velest_platform velest_warnings)
install(TARGETS velest RUNTIME DESTINATION bin)

# `cmake --build --preset demo` (the README's first command) runs the main job.
add_custom_target(demo COMMAND velest demo WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} USES_TERMINAL
  COMMENT "velest demo")
