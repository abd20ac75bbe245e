# Compile options shared by velest's own targets. Third-party code (GoogleTest,
# Eigen) does not get them.

# velest_warnings: warnings (as errors unless VELEST_WERROR=OFF) for our code.
add_library(velest_warnings INTERFACE)
target_compile_options(velest_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wconversion -Wsign-conversion -Wshadow
  -Wnon-virtual-dtor -Wold-style-cast -Wcast-align -Wnull-dereference
  -Wdouble-promotion -Wimplicit-fallthrough -Wformat=2)
if(VELEST_WERROR)
  target_compile_options(velest_warnings INTERFACE -Werror)
endif()

# velest_numerics: estimation and nn code. No fast-math: results must be
# reproducible across runs and builds, and NaN/Inf checks must not be optimised
# away. -ffp-contract=off keeps x86-64 builds bit-identical whatever -march is.
add_library(velest_numerics INTERFACE)
target_compile_options(velest_numerics INTERFACE -fno-fast-math -ffp-contract=off)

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
