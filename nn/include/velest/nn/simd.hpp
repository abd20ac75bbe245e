#pragma once
/// @file
/// Eight-lane float vectors (GCC/Clang vector extensions) and vectorised
/// sigmoid, tanh and leaky-ReLU for the GRU. One source compiles to AVX (one
/// ymm register), SSE2/NEON (two registers) or scalar code, whatever the
/// target. Functions take vectors by reference (never by value) so that the
/// x86 ABI of non-AVX builds does not depend on them.
///
/// exp() is Cephes' single-precision algorithm (range reduction by ln 2 in two
/// parts, degree-5 polynomial): about 1 ulp over the clamped range, so that
/// sigmoid/tanh agree with libm's to a few 1e-8 absolute.

#include <cstddef>
#include <cstdint>

namespace velest::nn::simd {

inline constexpr std::size_t kLanes = 8;
using v8f = float __attribute__((vector_size(32)));
using v8i = std::int32_t __attribute__((vector_size(32)));

#define VELEST_NN_INLINE [[gnu::always_inline]] inline

/// out = min(a, b), out = max(a, b) (b when a is NaN, like minps/maxps).
VELEST_NN_INLINE void min(const v8f& a, const v8f& b, v8f& out) noexcept {
#if defined(__AVX__)
  out = __builtin_ia32_minps256(a, b);
#else
  out = a < b ? a : b;
#endif
}
VELEST_NN_INLINE void max(const v8f& a, const v8f& b, v8f& out) noexcept {
#if defined(__AVX__)
  out = __builtin_ia32_maxps256(a, b);
#else
  out = a > b ? a : b;
#endif
}

/// exp()'s clamp limits, as vector constants.
inline constexpr v8f kExpHi = {88.3762626647949F, 88.3762626647949F, 88.3762626647949F, 88.3762626647949F,
                               88.3762626647949F, 88.3762626647949F, 88.3762626647949F, 88.3762626647949F};
inline constexpr v8f kExpLo = {-87.3F, -87.3F, -87.3F, -87.3F, -87.3F, -87.3F, -87.3F, -87.3F};

/// out = exp(x), x clamped to [-87.3, 88.37] (no denormal or infinite results).
VELEST_NN_INLINE void exp(const v8f& xin, v8f& out) noexcept {
  v8f x;
  min(xin, kExpHi, x);
  max(x, kExpLo, x);
  // n = round(x / ln 2) by the 1.5 * 2^23 trick (round to nearest, |t| < 2^22):
  // the low bits of tm's representation are n in two's complement.
  const v8f tm = x * 1.44269504088896341F + 12582912.0F;
  const v8f fx = tm - 12582912.0F;
  // r = x - n ln 2 with ln 2 in two parts (Cody-Waite): exact for every n here.
  v8f r = x - fx * 0.693359375F;
  r = r - fx * -2.12194440e-4F;
  v8f y = r * 1.9875691500E-4F + 1.3981999507E-3F;
  y = y * r + 8.3334519073E-3F;
  y = y * r + 4.1665795894E-2F;
  y = y * r + 1.6666665459E-1F;
  y = y * r + 5.0000001201E-1F;
  y = y * (r * r) + r + 1.0F;
  const v8i e = (__builtin_bit_cast(v8i, tm) << 23) + (127 << 23);
  out = y * __builtin_bit_cast(v8f, e);
}

/// x = 1 / (1 + exp(-x)).
VELEST_NN_INLINE void sigmoid(v8f& x) noexcept {
  v8f e;
  const v8f m = -x;
  exp(m, e);
  x = 1.0F / (1.0F + e);
}

/// x = tanh(x) = 1 - 2 / (1 + exp(2x)); absolute error a few 1e-8.
VELEST_NN_INLINE void tanh(v8f& x) noexcept {
  v8f e;
  const v8f x2 = x + x;
  exp(x2, e);
  x = 1.0F - 2.0F / (1.0F + e);
}

/// x = x >= 0 ? x : slope * x.
VELEST_NN_INLINE void leaky_relu(v8f& x, float slope) noexcept { x = x >= 0.0F ? x : x * slope; }

}  // namespace velest::nn::simd
