// The AVX2+FMA kernel (x86-64-v3), compiled with -mavx2 -mfma in a file of
// its own and called only when CPUID reports both: 8-lane ymm vectors, blocks
// of 64 rows (8 accumulators hide the FMA latency), multiply-adds fused unless
// VELEST_NN_FMA is 0.
#include <immintrin.h>  // the gather: GCC and clang name its builtin differently

#include <cstdint>

#include "velest/nn/kernel.hpp"

#if !defined(__AVX2__) || !defined(__FMA__)
#error "kernel_avx2.cpp must be compiled with -mavx2 -mfma"
#endif

namespace {

using usize = __SIZE_TYPE__;  // std::size_t without a standard header in this file

#include "kernel_avx2_ops.hpp"  // and kernel_x86_int.hpp

#include "kernel_body.hpp"
#include "kernel_fixed_body.hpp"

static_assert(Avx2Int::kMaxBlock == Avx2::kMaxBlock, "one packing for the float and fixed-point layers");

}  // namespace

namespace velest::nn::detail {
const KernelTable kAvx2Kernel{Kernel::avx2, Avx2::kMaxBlock,          &gru_step<Avx2>,
                              &dense<Avx2>, &fixed_gru_step<Avx2Int>, &fixed_dense<Avx2Int>};
}  // namespace velest::nn::detail
