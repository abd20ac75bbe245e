# nn: GRU inference (float and fixed point), the weights file format and the
# network's feature vector and feature files. No CAN or threads; the only files
# are the weights file (loaded at start-up) and the feature-file writer used by
# the off-car tools.
velest_module(nn STATIC src/weights.cpp src/gru.cpp src/gru_fixed.cpp src/feature_file.cpp src/kernel.cpp
              src/kernel_reference.cpp)
target_link_libraries(velest_nn PUBLIC velest_platform velest_numerics Eigen3::Eigen)

# The float network's kernels (include/velest/nn/kernel.hpp): x86-64 builds hold
# sse2 and avx2 (its own flags; run only where CPUID has AVX2 and FMA), ARM
# builds neon. VELEST_NN_FMA=OFF keeps multiply and add apart in them too.
option(VELEST_NN_FMA "fused multiply-add in the nn vector kernels (avx2, neon)" ON)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  target_sources(velest_nn PRIVATE src/kernel_sse2.cpp src/kernel_avx2.cpp src/kernel_avx512.cpp)
  set_source_files_properties(src/kernel_avx2.cpp PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma")
  set_source_files_properties(src/kernel_avx512.cpp PROPERTIES COMPILE_OPTIONS
    "-mavx512f;-mavx512bw;-mavx512vl;-mavx2;-mfma")
  target_compile_definitions(velest_nn PRIVATE VELEST_NN_KERNELS_X86=1)
elseif(CMAKE_SYSTEM_PROCESSOR MATCHES "^(aarch64|arm64|arm.*)$")
  target_sources(velest_nn PRIVATE src/kernel_neon.cpp)
  target_compile_definitions(velest_nn PRIVATE VELEST_NN_KERNELS_NEON=1)
endif()
if(VELEST_NN_FMA)
  target_compile_definitions(velest_nn PRIVATE VELEST_NN_FMA=1)
else()
  target_compile_definitions(velest_nn PRIVATE VELEST_NN_FMA=0)
endif()

# bench_gru: one time step of each variant and float kernel (bench preset).
velest_add_benchmark(bench_gru SOURCES bench/bench_gru.cpp LIBS velest_nn)
# count_gru: N steps of one network for instruction counts (callgrind; qemu in the
# ARM builds, where there is no benchmark library), beside the RTNeural stand-in.
add_executable(count_gru bench/count_gru.cpp)
target_link_libraries(count_gru PRIVATE velest_nn velest_warnings)
