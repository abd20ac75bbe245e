#pragma once
/// @file
/// atan and sin of two doubles at once, for the tyre model's Magic Formula (tyre_model.hpp): the
/// unscented tyre update evaluates it for 4 wheels at 7 sigma points a cycle, 3 atan and 1 sin each,
/// and glibc's one-at-a-time calls were a fifth of `velest replay`'s time (perf, stop 21).
///
/// Pair is the compilers' generic vector of two doubles (GCC and Clang `vector_size`): an SSE2 register
/// on x86-64's baseline, a NEON register on aarch64, two scalars on armhf. The functions are branch-free
/// polynomials with only +, -, *, / and bit operations (no contraction: velest_numerics builds with
/// -ffp-contract=off), so every target computes the same bits, lane by lane, and a lane's result does
/// not depend on the other lane.
///
/// Accuracy against glibc's correctly rounded functions, measured by test_pair_math over millions of
/// arguments: at most 2 ulp for atan on 2^-40 <= |x| <= 2^40 (and glibc's value at 0 and +-inf), and
/// for sin on [-pi, pi], the range C atan(.) of a Magic Formula with C < 2 reaches. The coefficients
/// are least-squares fits on Chebyshev nodes in 50-digit arithmetic (mpmath), rounded to double: the
/// reduced argument z = t^2 of
///   atan(t) = t + t z P(z), |t| <= tan(pi/8),   sin(b) = b + b z S(z), |b| <= pi/2.

#include <bit>
#include <cstddef>
#include <cstdint>
#include <limits>

#include "velest/platform/realtime.hpp"

namespace velest::estimation {

using Pair = double __attribute__((vector_size(16)));

namespace pair_detail {

using Bits = std::int64_t __attribute__((vector_size(16)));

inline constexpr std::int64_t kSignBit = std::numeric_limits<std::int64_t>::min();

[[gnu::always_inline]] VELEST_RT inline Pair splat(double v) noexcept { return Pair{v, v}; }
[[gnu::always_inline]] VELEST_RT inline Bits bits(Pair x) noexcept { return std::bit_cast<Bits>(x); }
[[gnu::always_inline]] VELEST_RT inline Pair pair(Bits b) noexcept { return std::bit_cast<Pair>(b); }
/// a where the mask lane is all ones, b where it is zero.
template <class Mask>
[[gnu::always_inline]] VELEST_RT inline Pair select(Mask m, Pair a, Pair b) noexcept {
  const Bits mb = std::bit_cast<Bits>(m);
  return pair((mb & bits(a)) | (~mb & bits(b)));
}
[[gnu::always_inline]] VELEST_RT inline Bits sign_of(Pair x) noexcept { return bits(x) & Bits{kSignBit, kSignBit}; }
[[gnu::always_inline]] VELEST_RT inline Pair magnitude(Pair x) noexcept {
  return pair(bits(x) & ~Bits{kSignBit, kSignBit});
}

// tan(pi/8) and tan(3 pi/8): the bounds of atan's three argument ranges.
inline constexpr double kTanPi8 = 0.41421356237309503;
inline constexpr double kTan3Pi8 = 2.414213562373095;
inline constexpr double kPi4 = 0.78539816339744831;
inline constexpr double kPi2 = 1.5707963267948966;
// pi as the sum of two doubles: pi - b is then exact to about 2^-105 for b in [pi/2, pi].
inline constexpr double kPiHi = 3.141592653589793;
inline constexpr double kPiLo = 1.2246467991473532e-16;

// atan(t) = t + t z P(z), z = t^2, |t| <= tan(pi/8); degree 11 (1 ulp on the reduced range).
inline constexpr double kAtanP[12] = {-0.33333333333333326, 0.19999999999997575,  -0.14285714285378395,
                                      0.1111111108766921,   -0.09090908128628628, 0.07692282442823326,
                                      -0.066662226198888,   0.058769855975500676, -0.05218195053785969,
                                      0.045027816530914574, -0.03345828485587056, 0.015180259821583797};
// sin(b) = b + b z S(z), z = b^2, |b| <= pi/2; degree 7 (1.6 ulp).
inline constexpr double kSinS[8] = {-0.16666666666666666,   0.00833333333333321,     -0.00019841269841214533,
                                    2.7557319212021904e-06, -2.5052106951355734e-08, 1.6058943534108974e-10,
                                    -7.64308811092882e-13,  2.7221623441283363e-15};

}  // namespace pair_detail

/// atan of each lane (rad), within 2 ulp of the correctly rounded value; atan(+-inf) = +-pi/2, NaN stays NaN.
[[gnu::always_inline]] VELEST_RT inline Pair atan_pair(Pair x) noexcept {
  using namespace pair_detail;
  const Pair a = magnitude(x);
  const auto mid = a > splat(kTanPi8);
  const auto big = a > splat(kTan3Pi8);
  const Pair one = splat(1.0);
  // One division reduces every range to |t| <= tan(pi/8): atan(a) = off + atan(num / den) with
  // (a, 1, 0), (a - 1, a + 1, pi/4) or (-1, a, pi/2).
  const Pair num = select(big, -one, select(mid, a - one, a));
  const Pair den = select(big, a, select(mid, a + one, one));
  const Pair off = select(big, splat(kPi2), select(mid, splat(kPi4), splat(0.0)));
  const Pair t = num / den;
  const Pair z = t * t;
  const Pair z2 = z * z;
  const Pair z4 = z2 * z2;
  const Pair z8 = z4 * z4;
  const auto c = [](std::size_t k) noexcept { return splat(kAtanP[k]); };
  // Estrin's scheme: the two lanes' chains are short, so latency, not throughput, bounds them.
  const Pair p01 = c(0) + c(1) * z;
  const Pair p23 = c(2) + c(3) * z;
  const Pair p45 = c(4) + c(5) * z;
  const Pair p67 = c(6) + c(7) * z;
  const Pair p89 = c(8) + c(9) * z;
  const Pair pab = c(10) + c(11) * z;
  const Pair p = (p01 + p23 * z2) + (p45 + p67 * z2) * z4 + (p89 + pab * z2) * z8;
  const Pair r = off + (t + t * (z * p));
  return pair(bits(r) | sign_of(x));
}

/// sin of each lane, within 2 ulp of the correctly rounded value for |x| <= pi (not reduced beyond:
/// callers keep to that range, tyre_model.hpp checks it).
[[gnu::always_inline]] VELEST_RT inline Pair sin_pair(Pair x) noexcept {
  using namespace pair_detail;
  const Pair a = magnitude(x);
  // sin(a) = sin(pi - a): b in [0, pi/2].
  const Pair b = select(a > splat(kPi2), (splat(kPiHi) - a) + splat(kPiLo), a);
  const Pair z = b * b;
  const Pair z2 = z * z;
  const Pair z4 = z2 * z2;
  const auto c = [](std::size_t k) noexcept { return splat(kSinS[k]); };
  const Pair p = (c(0) + c(1) * z) + (c(2) + c(3) * z) * z2 + ((c(4) + c(5) * z) + (c(6) + c(7) * z) * z2) * z4;
  const Pair r = b + b * (z * p);
  return pair(bits(r) | sign_of(x));
}

/// One double through the same lanes (the very bits a Pair lane gives).
VELEST_RT inline double atan_lane(double x) noexcept { return atan_pair(Pair{x, x})[0]; }
VELEST_RT inline double sin_lane(double x) noexcept { return sin_pair(Pair{x, x})[0]; }

}  // namespace velest::estimation
