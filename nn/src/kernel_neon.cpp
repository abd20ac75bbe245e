// The NEON kernel (aarch64; armhf built with -mfpu=neon-vfpv4): 4-lane q
// registers through arm_neon.h (GCC does not vectorise plain float vectors on
// 32-bit ARM, whose NEON is not IEEE-complete). Blocks of 32 rows (8
// accumulators); multiply-adds fused (vfma) unless
// VELEST_NN_FMA is 0. armhf NEON flushes subnormals to zero and has no vector
// divide: 1/b is the reciprocal estimate refined by two Newton steps.
#include <arm_neon.h>

#include <cstdint>

#include "velest/nn/kernel.hpp"

#if !defined(__ARM_NEON)
#error "kernel_neon.cpp needs NEON"
#endif

namespace {

using usize = __SIZE_TYPE__;  // std::size_t without a standard header in this file

struct Neon {
  using V = float32x4_t;
  static constexpr usize kL = 4;
  // 32 rows: 8 accumulators. 64 (16 accumulators of aarch64's 32 registers)
  // spills once four columns' weights are in flight (measured on aarch64:
  // 11.0k instructions a step against 9.3k).
  static constexpr usize kMaxBlock = 32;
  static V load(const float* p) noexcept { return vld1q_f32(p); }
  static void store(float* p, V v) noexcept { vst1q_f32(p, v); }
  static V splat(float s) noexcept { return vdupq_n_f32(s); }
  static V add(V a, V b) noexcept { return vaddq_f32(a, b); }
  static V sub(V a, V b) noexcept { return vsubq_f32(a, b); }
  static V mul(V a, V b) noexcept { return vmulq_f32(a, b); }
#if defined(__aarch64__)
  static V div(V a, V b) noexcept { return vdivq_f32(a, b); }
#else
  static V div(V a, V b) noexcept {
    V r = vrecpeq_f32(b);
    r = vmulq_f32(vrecpsq_f32(b, r), r);
    r = vmulq_f32(vrecpsq_f32(b, r), r);
    return vmulq_f32(a, r);
  }
#endif
#if VELEST_NN_FMA
  static V madd(V acc, V a, V b) noexcept { return vfmaq_f32(acc, a, b); }
  static V nmadd(V acc, V a, V b) noexcept { return vfmsq_f32(acc, a, b); }
#else
  static V madd(V acc, V a, V b) noexcept { return vaddq_f32(acc, vmulq_f32(a, b)); }
  static V nmadd(V acc, V a, V b) noexcept { return vsubq_f32(acc, vmulq_f32(a, b)); }
#endif
#if defined(__aarch64__) && VELEST_NN_FMA
  /// acc + w * a4[L] in one fmla by element.
  static constexpr bool kLaneMadd = true;
  template <int L>
  static V madd_lane(V acc, V w, V a4) noexcept {
    return vfmaq_laneq_f32(acc, w, a4, L);
  }
#elif defined(__aarch64__)
  static constexpr bool kLaneMadd = true;
  template <int L>
  static V madd_lane(V acc, V w, V a4) noexcept {
    return vaddq_f32(acc, vmulq_laneq_f32(w, a4, L));
  }
#else
  // armhf: no by-element vfma, and with 8 accumulators of 16 q registers a
  // vector of four inputs spills (measured: 26.8k instructions a step against
  // 17.2k with a broadcast load per column, vld1.32 {d[]}).
  static constexpr bool kLaneMadd = false;
  template <int L>
  static V madd_lane(V acc, V w, V a4) noexcept;
#endif
  static V min(V a, V b) noexcept { return vminq_f32(a, b); }
  static V max(V a, V b) noexcept { return vmaxq_f32(a, b); }
  static V pow2n(V tm) noexcept {
    return vreinterpretq_f32_s32(vaddq_s32(vshlq_n_s32(vreinterpretq_s32_f32(tm), 23), vdupq_n_s32(127 << 23)));
  }
  static V leaky(V x, V slope) noexcept { return vbslq_f32(vcgeq_f32(x, vdupq_n_f32(0.0F)), x, vmulq_f32(x, slope)); }
  static float hsum(V v) noexcept {
    return (vgetq_lane_f32(v, 0) + vgetq_lane_f32(v, 2)) + (vgetq_lane_f32(v, 1) + vgetq_lane_f32(v, 3));
  }
};

/// Fixed point: 4 int32 lanes. NEON has no multiply-add-pairs: vmull_s16 of
/// each half, then a pairwise add (4 instructions per 8 multiply-adds, where
/// x86's pmaddwd takes 1).
struct NeonInt {
  using VI = int32x4_t;
  using VS = int16x8_t;
  static constexpr usize kL = 4;
  static constexpr usize kMaxBlock = Neon::kMaxBlock;  // the packing is the float kernel's
  static VI spliti(std::int32_t s) noexcept { return vdupq_n_s32(s); }
  static VI loadi(const std::int32_t* p) noexcept { return vld1q_s32(p); }
  static void storei(std::int32_t* p, VI v) noexcept { vst1q_s32(p, v); }
  static VS loads(const std::int16_t* p) noexcept { return vld1q_s16(p); }
  static VS pair(const std::int16_t* a) noexcept {
    std::int32_t p = 0;
    __builtin_memcpy(&p, a, sizeof p);
    return vreinterpretq_s16_s32(vdupq_n_s32(p));
  }
  static VI pairwise(int32x4_t lo, int32x4_t hi) noexcept {
#if defined(__aarch64__)
    return vpaddq_s32(lo, hi);
#else
    return vcombine_s32(vpadd_s32(vget_low_s32(lo), vget_high_s32(lo)), vpadd_s32(vget_low_s32(hi), vget_high_s32(hi)));
#endif
  }
  static VI maddi(VI acc, VS w, VS p) noexcept {
    return vaddq_s32(
        acc, pairwise(vmull_s16(vget_low_s16(w), vget_low_s16(p)), vmull_s16(vget_high_s16(w), vget_high_s16(p))));
  }
#if defined(__aarch64__)
  /// aarch64: the products of each half accumulate apart (smlal, smlal2: one
  /// instruction per 4 multiply-adds), added pairwise once per block. Partial
  /// sums are bounded by the whole row's, so they cannot overflow either.
  struct VA {
    int32x4_t lo, hi;  ///< lanes: row 2k column c, row 2k column c+1, ...
  };
  static VA acc_init(std::int32_t half) noexcept {
    const int32x4_t h = vsetq_lane_s32(half, vsetq_lane_s32(half, vdupq_n_s32(0), 0), 2);
    return {h, h};
  }
  static VI acc_finish(VA a) noexcept { return vpaddq_s32(a.lo, a.hi); }
  static VA madd(VA a, VS w, VS p) noexcept {
    return {vmlal_s16(a.lo, vget_low_s16(w), vget_low_s16(p)), vmlal_high_s16(a.hi, w, p)};
  }
#else
  // armhf: 16 q registers hold 8 accumulators, not 16 half ones.
  using VA = VI;
  static VA acc_init(std::int32_t half) noexcept { return spliti(half); }
  static VI acc_finish(VA a) noexcept { return a; }
  static VA madd(VA a, VS w, VS p) noexcept { return maddi(a, w, p); }
#endif
  static VI mul_lo16(VI a, VI b) noexcept {
    return vmulq_s32(vshrq_n_s32(vshlq_n_s32(a, 16), 16), b);  // the signed low half times b
  }
  static VI load16(const std::int16_t* p) noexcept { return vmovl_s16(vld1_s16(p)); }
  static void store16(std::int16_t* p, VI v) noexcept { vst1_s16(p, vmovn_s32(v)); }
  static VI gather(const std::int32_t* t, VI idx) noexcept {
    const std::int32_t e[4] = {t[vgetq_lane_s32(idx, 0)], t[vgetq_lane_s32(idx, 1)], t[vgetq_lane_s32(idx, 2)],
                               t[vgetq_lane_s32(idx, 3)]};
    return vld1q_s32(e);
  }
  static std::int32_t hsumi(VI v) noexcept {
    return (vgetq_lane_s32(v, 0) + vgetq_lane_s32(v, 2)) + (vgetq_lane_s32(v, 1) + vgetq_lane_s32(v, 3));
  }
};

#include "kernel_body.hpp"
#include "kernel_fixed_body.hpp"

static_assert(NeonInt::kMaxBlock == Neon::kMaxBlock, "one packing for the float and fixed-point layers");

}  // namespace

namespace velest::nn::detail {
const KernelTable kNeonKernel{Kernel::neon, Neon::kMaxBlock,          &gru_step<Neon>,
                              &dense<Neon>, &fixed_gru_step<NeonInt>, &fixed_dense<NeonInt>};
}  // namespace velest::nn::detail
