# Compile options shared by velest's own targets. Third-party code (GoogleTest,
# Eigen) does not get them.

# velest_warnings: warnings (as errors unless VELEST_WERROR=OFF) for our code.
# Not enabled: -Wnull-dereference (GCC 12 flags checked pointers after inlining at -O3).
add_library(velest_warnings INTERFACE)
target_compile_options(velest_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wconversion -Wsign-conversion -Wshadow
  -Wnon-virtual-dtor -Wold-style-cast -Wcast-align
  -Wdouble-promotion -Wimplicit-fallthrough -Wformat=2)
# GCC 12 reports -Wrestrict false positives inside libstdc++'s std::string at
# -O2/-O3 (GCC bug 105329); they are not about our code.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  target_compile_options(velest_warnings INTERFACE -Wno-restrict)
endif()
if(VELEST_WERROR)
  target_compile_options(velest_warnings INTERFACE -Werror)
endif()

# velest_numerics: estimation and nn code. No fast-math: results must be
# reproducible across runs and builds, and NaN/Inf checks must not be optimised
# away. -ffp-contract=off keeps x86-64 builds bit-identical whatever -march is.
add_library(velest_numerics INTERFACE)
target_compile_options(velest_numerics INTERFACE -fno-fast-math -ffp-contract=off)

# libFuzzer builds (the fuzz preset): every object instrumented for coverage
# and checked by ASan + UBSan; only the fuzz targets link libFuzzer's main.
if(VELEST_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# Whole-build sanitizers (set by the asan/tsan presets).
if(VELEST_SANITIZE)
  add_compile_options(-fsanitize=${VELEST_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${VELEST_SANITIZE})
endif()

# velest_module(<name> [INTERFACE]): the library target velest_<name> of one
# top-level folder, with its public headers under <folder>/include.
function(velest_module name)
  add_library(velest_${name} ${ARGN})
  add_library(velest::${name} ALIAS velest_${name})
  if("INTERFACE" IN_LIST ARGN)
    set(scope INTERFACE)
  else()
    set(scope PUBLIC)
    target_link_libraries(velest_${name} PRIVATE velest_warnings)
  endif()
  target_include_directories(velest_${name} ${scope}
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:include>)
endfunction()

# velest::toml: toml++ (Debian's libtomlplusplus-dev) header-only, so that the
# cross builds can use it too: the host's /usr/include must not be on a cross
# compiler's include path, so only the toml++ folder is linked into the build tree.
find_path(VELEST_TOMLPP_INCLUDE toml++/toml.h PATHS /usr/include NO_CMAKE_FIND_ROOT_PATH REQUIRED)
file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/_deps/include)
file(CREATE_LINK ${VELEST_TOMLPP_INCLUDE}/toml++ ${CMAKE_BINARY_DIR}/_deps/include/toml++ SYMBOLIC)
add_library(velest_toml INTERFACE)
add_library(velest::toml ALIAS velest_toml)
# Same name as the package's own target, so find_package(tomlplusplus) callers get this one.
add_library(tomlplusplus::tomlplusplus ALIAS velest_toml)
target_include_directories(velest_toml SYSTEM INTERFACE ${CMAKE_BINARY_DIR}/_deps/include)
target_compile_definitions(velest_toml INTERFACE TOML_HEADER_ONLY=1)
