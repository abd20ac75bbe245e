# dbcgen: the DBC -> C++ code generator. The generated files are committed;
# `cmake --build <dir> --target dbcgen` regenerates them after a DBC edit, and
# the ctest `dbcgen_check` (test/drivers) fails when they are out of date.
find_package(Python3 COMPONENTS Interpreter QUIET)
if(Python3_FOUND AND NOT CMAKE_CROSSCOMPILING)
  add_custom_target(dbcgen
    COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/dbcgen.py
            --dbc ${PROJECT_SOURCE_DIR}/drivers/velest.dbc --out-dir ${PROJECT_SOURCE_DIR}/drivers
    COMMENT "dbcgen: regenerating drivers/ from drivers/velest.dbc" VERBATIM)
endif()
