#pragma once
// The AVX2+FMA kernel's operations (kernel_body.hpp's and kernel_fixed_body.hpp's
// `O`): 8-lane ymm vectors, blocks of 64 rows. Included inside the anonymous
// namespace of kernel_avx2.cpp and of kernel_avx512.cpp (its kernel for hidden
// sizes that are not a multiple of 16), after `usize` and immintrin.h, and
// compiled with each file's target flags.

#include "kernel_x86_int.hpp"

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
