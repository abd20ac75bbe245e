// The AVX-512 kernel (AVX512F, BW and VL with FMA: Skylake-X, Ice Lake, Zen 4
// and later), compiled with -mavx512f -mavx512bw -mavx512vl -mavx2 -mfma in a
// file of its own and called only when CPUID reports them all: 16-lane zmm
// vectors, blocks of 128 rows (8 accumulators), vpmaddwd on 16 rows x 2
// columns and vpgatherdd on 16 lanes for the fixed point. Hidden sizes that
// are not a multiple of 16 (blocks of 8 rows, or a gate loop of 8 lanes) take
// the AVX2 kernel's operations compiled here (kernel_avx2_ops.hpp), so the
// packing (kernel.hpp's blocks, at most 128 rows) is this kernel's throughout.
#include <immintrin.h>

#include <cstdint>

#include "velest/nn/kernel.hpp"

#if !defined(__AVX512F__) || !defined(__AVX512BW__) || !defined(__AVX512VL__) || !defined(__FMA__)
#error "kernel_avx512.cpp must be compiled with -mavx512f -mavx512bw -mavx512vl -mavx2 -mfma"
#endif

namespace {

using usize = __SIZE_TYPE__;  // std::size_t without a standard header in this file

#include "kernel_avx2_ops.hpp"  // and kernel_x86_int.hpp

struct Avx512 {
  using V = float __attribute__((vector_size(64)));
  using VI = std::int32_t __attribute__((vector_size(64)));
  static constexpr usize kL = 16;
  static constexpr usize kMaxBlock = 128;
  static V load(const float* p) noexcept {
    V v;
    __builtin_memcpy(&v, p, sizeof v);
    return v;
  }
  static void store(float* p, V v) noexcept { __builtin_memcpy(p, &v, sizeof v); }
  static V splat(float s) noexcept { return V{} + s; }
  static V add(V a, V b) noexcept { return a + b; }
  static V sub(V a, V b) noexcept { return a - b; }
  static V mul(V a, V b) noexcept { return a * b; }
  static V div(V a, V b) noexcept { return a / b; }
#if VELEST_NN_FMA
  static V madd(V acc, V a, V b) noexcept {
    return __builtin_bit_cast(V, _mm512_fmadd_ps(__builtin_bit_cast(__m512, a), __builtin_bit_cast(__m512, b),
                                                 __builtin_bit_cast(__m512, acc)));
  }
  static V nmadd(V acc, V a, V b) noexcept {
    return __builtin_bit_cast(V, _mm512_fnmadd_ps(__builtin_bit_cast(__m512, a), __builtin_bit_cast(__m512, b),
                                                  __builtin_bit_cast(__m512, acc)));
  }
#else
  static V madd(V acc, V a, V b) noexcept { return acc + a * b; }
  static V nmadd(V acc, V a, V b) noexcept { return acc - a * b; }
#endif
  static constexpr bool kLaneMadd = false;  // vbroadcastss from memory, as avx2
  template <int L>
  static V madd_lane(V acc, V w, V a4) noexcept;
  // vminps/vmaxps (a < b ? a : b is minps' definition): the intrinsics' undefined
  // source trips GCC 12's -Wmaybe-uninitialized.
  static V min(V a, V b) noexcept { return a < b ? a : b; }
  static V max(V a, V b) noexcept { return a > b ? a : b; }
  static V pow2n(V tm) noexcept { return __builtin_bit_cast(V, (__builtin_bit_cast(VI, tm) << 23) + (127 << 23)); }
  static V leaky(V x, V slope) noexcept { return x >= V{} ? x : x * slope; }
  static float hsum(V v) noexcept {
    float s[16];
    __builtin_memcpy(s, &v, sizeof s);
    float t[8];
    for (usize i = 0; i < 8; ++i) {
      t[i] = s[i] + s[i + 8];
    }
    return ((t[0] + t[4]) + (t[1] + t[5])) + ((t[2] + t[6]) + (t[3] + t[7]));
  }
};

/// Fixed point: 16 int32 lanes; vpmaddwd takes 16 rows x 2 columns.
using VInt32x16 = std::int32_t __attribute__((vector_size(64)));
using VInt16x32 = std::int16_t __attribute__((vector_size(64)));
using VInt16x16 = std::int16_t __attribute__((vector_size(32)));
struct Avx512Int : X86Int<VInt32x16, VInt16x32, VInt16x16, Avx512Int> {
  static constexpr usize kMaxBlock = 128;
  static VI pmaddwd(VS a, VS b) noexcept {
    return __builtin_bit_cast(VI, _mm512_madd_epi16(__builtin_bit_cast(__m512i, a), __builtin_bit_cast(__m512i, b)));
  }
  static void store16(std::int16_t* p, VI v) noexcept {
    const VH s = __builtin_convertvector(v, VH);  // within int16 already (clamped)
    __builtin_memcpy(p, &s, sizeof s);
  }
  static VI gather(const std::int32_t* t, VI idx) noexcept {
    // The masked form with a zero source: the plain one's undefined source trips GCC 12's -Wmaybe-uninitialized.
    // Without optimisation (debug builds) the intrinsic is a macro that hands its __mmask16 to a builtin
    // taking a short: GCC 12's -Wsign-conversion flags GCC's own header code, not ours.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wsign-conversion"
    return __builtin_bit_cast(
        VI, _mm512_mask_i32gather_epi32(_mm512_setzero_si512(), 0xFFFF, __builtin_bit_cast(__m512i, idx), t, 4));
#pragma GCC diagnostic pop
  }
  static std::int32_t hsumi(VI v) noexcept {
    std::int32_t s[16];
    __builtin_memcpy(s, &v, sizeof s);
    std::int32_t t = 0;
    for (const std::int32_t e : s) {
      t += e;
    }
    return t;
  }
};

#include "kernel_body.hpp"
#include "kernel_fixed_body.hpp"

static_assert(Avx512Int::kMaxBlock == Avx512::kMaxBlock, "one packing for the float and fixed-point layers");

// 16 lanes where the hidden size (so every block and the gate loop) is a
// multiple of 16, the 8-lane operations otherwise; the same for the dense
// head's columns (a multiple of 8, or of 16 int16 pairs for the fixed point).
void avx512_gru_step(const velest::nn::detail::FloatLayerView& l, const float* x, float* h) noexcept {
  if (l.hidden % Avx512::kL == 0) {
    gru_step<Avx512>(l, x, h);
  } else {
    gru_step<Avx2>(l, x, h);
  }
}
void avx512_dense(const float* w, usize rows, usize cols, const float* h, float* y) noexcept {
  if (cols % Avx512::kL == 0) {
    dense<Avx512>(w, rows, cols, h, y);
  } else {
    dense<Avx2>(w, rows, cols, h, y);
  }
}
void avx512_fixed_gru_step(const velest::nn::detail::FixedLayerView& l, const std::int16_t* x,
                           std::int16_t* h) noexcept {
  if (l.hidden % Avx512Int::kL == 0) {
    fixed_gru_step<Avx512Int>(l, x, h);
  } else {
    fixed_gru_step<Avx2Int>(l, x, h);
  }
}
void avx512_fixed_dense(const std::int16_t* w, usize rows, usize cols, const std::int16_t* h,
                        std::int32_t* y) noexcept {
  if (cols % (2 * Avx512Int::kL) == 0) {
    fixed_dense<Avx512Int>(w, rows, cols, h, y);
  } else {
    fixed_dense<Avx2Int>(w, rows, cols, h, y);
  }
}

}  // namespace

namespace velest::nn::detail {
const KernelTable kAvx512Kernel{Kernel::avx512, Avx512::kMaxBlock,      &avx512_gru_step,
                                &avx512_dense,  &avx512_fixed_gru_step, &avx512_fixed_dense};
}  // namespace velest::nn::detail
