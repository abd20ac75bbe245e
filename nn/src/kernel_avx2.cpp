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

struct Avx2 {
  using V = float __attribute__((vector_size(32)));
  using VI = std::int32_t __attribute__((vector_size(32)));
  static constexpr usize kL = 8;
  static constexpr usize kMaxBlock = 64;
  static V load(const float* p) noexcept {
    V v;
    __builtin_memcpy(&v, p, sizeof v);
    return v;
  }
  static void store(float* p, V v) noexcept { __builtin_memcpy(p, &v, sizeof v); }
  static V splat(float s) noexcept { return V{s, s, s, s, s, s, s, s}; }
  static V add(V a, V b) noexcept { return a + b; }
  static V sub(V a, V b) noexcept { return a - b; }
  static V mul(V a, V b) noexcept { return a * b; }
  static V div(V a, V b) noexcept { return a / b; }
#if VELEST_NN_FMA
  static V madd(V acc, V a, V b) noexcept { return __builtin_ia32_vfmaddps256(a, b, acc); }
  static V nmadd(V acc, V a, V b) noexcept { return __builtin_ia32_vfmaddps256(-a, b, acc); }
#else
  static V madd(V acc, V a, V b) noexcept { return acc + a * b; }
  static V nmadd(V acc, V a, V b) noexcept { return acc - a * b; }
#endif
  static constexpr bool kLaneMadd = false;  // vbroadcastss from memory is one instruction already
  template <int L>
  static V madd_lane(V acc, V w, V a4) noexcept;
  static V min(V a, V b) noexcept { return __builtin_ia32_minps256(a, b); }
  static V max(V a, V b) noexcept { return __builtin_ia32_maxps256(a, b); }
  static V pow2n(V tm) noexcept { return __builtin_bit_cast(V, (__builtin_bit_cast(VI, tm) << 23) + (127 << 23)); }
  static V leaky(V x, V slope) noexcept { return x >= V{} ? x : x * slope; }
  static float hsum(V v) noexcept { return ((v[0] + v[4]) + (v[1] + v[5])) + ((v[2] + v[6]) + (v[3] + v[7])); }
};

#include "kernel_x86_int.hpp"

/// Fixed point: 8 int32 lanes; vpmaddwd takes 8 rows x 2 columns, vpgatherdd the tables.
using VInt32x8 = std::int32_t __attribute__((vector_size(32)));
using VInt16x16 = std::int16_t __attribute__((vector_size(32)));
using VInt16x8 = std::int16_t __attribute__((vector_size(16)));
struct Avx2Int : X86Int<VInt32x8, VInt16x16, VInt16x8, Avx2Int> {
  static constexpr usize kMaxBlock = 64;
  static VI pmaddwd(VS a, VS b) noexcept { return __builtin_ia32_pmaddwd256(a, b); }
  static void store16(std::int16_t* p, VI v) noexcept {
    const VH s = __builtin_convertvector(v, VH);  // within int16 already (clamped)
    __builtin_memcpy(p, &s, sizeof s);
  }
  static VI gather(const std::int32_t* t, VI idx) noexcept {
    return __builtin_bit_cast(VI, _mm256_i32gather_epi32(t, __builtin_bit_cast(__m256i, idx), 4));
  }
  static std::int32_t hsumi(VI v) noexcept { return ((v[0] + v[4]) + (v[1] + v[5])) + ((v[2] + v[6]) + (v[3] + v[7])); }
};

#include "kernel_body.hpp"
#include "kernel_fixed_body.hpp"

static_assert(Avx2Int::kMaxBlock == Avx2::kMaxBlock, "one packing for the float and fixed-point layers");

}  // namespace

namespace velest::nn::detail {
const KernelTable kAvx2Kernel{Kernel::avx2, Avx2::kMaxBlock,          &gru_step<Avx2>,
                              &dense<Avx2>, &fixed_gru_step<Avx2Int>, &fixed_dense<Avx2Int>};
}  // namespace velest::nn::detail
