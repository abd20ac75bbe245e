// The SSE2 kernel (the x86-64 baseline): 4-lane xmm vectors, blocks of 32
// rows (8 accumulators + broadcast + weight of the 16 xmm registers). SSE2
// has no FMA: multiply and add stay separate.
#include <cstdint>

#include "velest/nn/kernel.hpp"

#if !defined(__SSE2__)
#error "kernel_sse2.cpp is for x86-64 builds"
#endif

namespace {

using usize = __SIZE_TYPE__;  // std::size_t without a standard header in this file

struct Sse2 {
  using V = float __attribute__((vector_size(16)));
  using VI = std::int32_t __attribute__((vector_size(16)));
  static constexpr usize kL = 4;
  static constexpr usize kMaxBlock = 32;
  // Every vector the kernel loads or stores is 16-byte aligned (kernel.hpp's
  // FloatLayerView), so that mulps/addps can take it from memory.
  static V load(const float* p) noexcept {
    V v;
    __builtin_memcpy(&v, __builtin_assume_aligned(p, 16), sizeof v);
    return v;
  }
  static void store(float* p, V v) noexcept { __builtin_memcpy(__builtin_assume_aligned(p, 16), &v, sizeof v); }
  static V splat(float s) noexcept { return V{s, s, s, s}; }
  static V add(V a, V b) noexcept { return a + b; }
  static V sub(V a, V b) noexcept { return a - b; }
  static V mul(V a, V b) noexcept { return a * b; }
  static V div(V a, V b) noexcept { return a / b; }
  static V madd(V acc, V a, V b) noexcept { return acc + a * b; }
  static V nmadd(V acc, V a, V b) noexcept { return acc - a * b; }
  /// acc + w * a4[L]: pshufd makes the broadcast in a fresh register (one
  /// instruction, where movss + shufps take two).
  static constexpr bool kLaneMadd = true;
  template <int L>
  static V madd_lane(V acc, V w, V a4) noexcept {
    return acc + w * __builtin_bit_cast(V, __builtin_ia32_pshufd(__builtin_bit_cast(VI, a4), L * 0x55));
  }
  static V min(V a, V b) noexcept { return __builtin_ia32_minps(a, b); }
  static V max(V a, V b) noexcept { return __builtin_ia32_maxps(a, b); }
  static V pow2n(V tm) noexcept { return __builtin_bit_cast(V, (__builtin_bit_cast(VI, tm) << 23) + (127 << 23)); }
  static V leaky(V x, V slope) noexcept { return x >= V{} ? x : x * slope; }
  static float hsum(V v) noexcept { return (v[0] + v[2]) + (v[1] + v[3]); }
};

#include "kernel_x86_int.hpp"

/// Fixed point: 4 int32 lanes; pmaddwd (SSE2) takes 4 rows x 2 columns.
using VInt32x4 = std::int32_t __attribute__((vector_size(16)));
using VInt16x8 = std::int16_t __attribute__((vector_size(16)));
using VInt16x4 = std::int16_t __attribute__((vector_size(8)));
struct Sse2Int : X86Int<VInt32x4, VInt16x8, VInt16x4, Sse2Int> {
  static constexpr usize kMaxBlock = 32;
  static VI pmaddwd(VS a, VS b) noexcept { return __builtin_ia32_pmaddwd128(a, b); }
  static void store16(std::int16_t* p, VI v) noexcept {
    const VS s = __builtin_ia32_packssdw128(v, v);
    __builtin_memcpy(p, &s, 8);
  }
  static VI gather(const std::int32_t* t, VI idx) noexcept { return VI{t[idx[0]], t[idx[1]], t[idx[2]], t[idx[3]]}; }
  static std::int32_t hsumi(VI v) noexcept { return (v[0] + v[2]) + (v[1] + v[3]); }
};

#include "kernel_body.hpp"
#include "kernel_fixed_body.hpp"

static_assert(Sse2Int::kMaxBlock == Sse2::kMaxBlock, "one packing for the float and fixed-point layers");

}  // namespace

namespace velest::nn::detail {
const KernelTable kSse2Kernel{Kernel::sse2, Sse2::kMaxBlock,          &gru_step<Sse2>,
                              &dense<Sse2>, &fixed_gru_step<Sse2Int>, &fixed_dense<Sse2Int>};
}  // namespace velest::nn::detail
