#pragma once
// The vector kernels' body, written once over an instruction set's operations
// `O` (kernel_sse2.cpp, kernel_avx2.cpp, kernel_neon.cpp define them):
//   O::V, O::kL (lanes), O::kMaxBlock (rows of accumulators that fit the
//   registers), load, store, splat, add, sub, mul, div, madd(acc, a, b) =
//   acc + a b, nmadd(acc, a, b) = acc - a b (fused where the kernel fuses),
//   min, max, pow2n (2^n from exp's rounding constant), leaky, hsum.
// Each kernel file includes it inside an anonymous namespace and compiles it
// with its own target flags; it uses no standard library templates, so that
// no inline function compiled for AVX2 can be merged into the portable code.
//
// exp() is Cephes' single-precision algorithm (range reduction by ln 2 in two
// parts), x clamped to [-87.3, 88.37], with a shorter polynomial: 2e-7
// relative, so sigmoid agrees with libm's 1 / (1 + exp(-x)) to 1e-7 absolute.
// tanh is a rational function (below): 4e-7.

#define VELEST_NN_INLINE [[gnu::always_inline]] inline
// (usize: std::size_t, defined by the including file.)

template <class O>
VELEST_NN_INLINE typename O::V exp(typename O::V x) noexcept {
  using V = typename O::V;
  x = O::min(x, O::splat(88.3762626647949F));
  x = O::max(x, O::splat(-87.3F));
  // n = round(x / ln 2) by the 1.5 * 2^23 trick: the low bits of tm are n.
  const V big = O::splat(12582912.0F);
  const V tm = O::madd(big, x, O::splat(1.44269504088896341F));
  const V fx = O::sub(tm, big);
  V r = O::nmadd(x, fx, O::splat(0.693359375F));
  r = O::nmadd(r, fx, O::splat(-2.12194440e-4F));
  // exp(r) = 1 + r + r^2 P(r) on |r| <= ln 2 / 2, P of degree 3 (Cephes' has
  // degree 5): refitted for relative error, 1.9e-7 against Cephes' 8e-8 (the
  // sigmoid's absolute error stays 1e-7, float rounding near 1 dominating).
  V y = O::madd(O::splat(4.189892858e-02F), r, O::splat(8.311561309e-03F));
  y = O::madd(O::splat(1.666715294e-01F), y, r);
  y = O::madd(O::splat(4.999917150e-01F), y, r);
  y = O::add(O::madd(r, y, O::mul(r, r)), O::splat(1.0F));
  return O::mul(y, O::pow2n(tm));
}

/// 1 / (1 + exp(-x)); -0.0 - x is -x exactly, so the negation is one sign flip.
template <class O>
VELEST_NN_INLINE typename O::V sigmoid(typename O::V x) noexcept {
  const typename O::V one = O::splat(1.0F);
  return O::div(one, O::add(one, exp<O>(O::sub(O::splat(-0.0F), x))));
}

/// tanh: Eigen's rational approximation (generic_fast_tanh_float, what the
/// RTNeural stand-in evaluates), x P(x^2) / Q(x^2) with P odd of degree 13 and
/// Q even of degree 6, x clamped to +-7.905 (beyond, tanh is +-1 to 2.7e-7):
/// within 4e-7 of libm's tanh, in 10 multiply-adds and a divide where
/// 1 - 2 / (1 + exp(2x)) takes 18 operations and a divide.
template <class O>
VELEST_NN_INLINE typename O::V tanh(typename O::V x) noexcept {
  using V = typename O::V;
  x = O::max(O::min(x, O::splat(7.90531110763549805F)), O::splat(-7.90531110763549805F));
  const V x2 = O::mul(x, x);
  V p = O::madd(O::splat(2.00018790482477e-13F), x2, O::splat(-2.76076847742355e-16F));
  p = O::madd(O::splat(-8.60467152213735e-11F), x2, p);
  p = O::madd(O::splat(5.12229709037114e-08F), x2, p);
  p = O::madd(O::splat(1.48572235717979e-05F), x2, p);
  p = O::madd(O::splat(6.37261928875436e-04F), x2, p);
  p = O::madd(O::splat(4.89352455891786e-03F), x2, p);
  V q = O::madd(O::splat(1.18534705686654e-04F), x2, O::splat(1.19825839466702e-06F));
  q = O::madd(O::splat(2.26843463243900e-03F), x2, q);
  q = O::madd(O::splat(4.89352518554385e-03F), x2, q);
  return O::div(O::mul(x, p), q);
}

/// acc[v] += W[block rows v, c] * a[c] for the block's columns c < n; returns
/// the weights past them. Where O has a lane-indexed multiply-add (O::kLaneMadd:
/// sse2's pshufd, aarch64's fmla by element), four columns share one load of a.
template <class O, usize B>
VELEST_NN_INLINE const float* columns(const float* w, const float* a, usize n, typename O::V* acc) noexcept {
  using V = typename O::V;
  constexpr usize kV = B / O::kL;
  usize c = 0;
  if constexpr (O::kLaneMadd) {
#pragma GCC unroll 2
    for (; c + 4 <= n; c += 4) {
      const V a4 = O::load(a + c);
      for (usize v = 0; v < kV; ++v) {
        acc[v] = O::template madd_lane<0>(acc[v], O::load(w + v * O::kL), a4);
      }
      for (usize v = 0; v < kV; ++v) {
        acc[v] = O::template madd_lane<1>(acc[v], O::load(w + B + v * O::kL), a4);
      }
      for (usize v = 0; v < kV; ++v) {
        acc[v] = O::template madd_lane<2>(acc[v], O::load(w + 2 * B + v * O::kL), a4);
      }
      for (usize v = 0; v < kV; ++v) {
        acc[v] = O::template madd_lane<3>(acc[v], O::load(w + 3 * B + v * O::kL), a4);
      }
      w += 4 * B;
    }
  }
#pragma GCC unroll 4
  for (; c < n; ++c) {
    const V s = O::splat(a[c]);
    for (usize v = 0; v < kV; ++v) {
      acc[v] = O::madd(acc[v], O::load(w + v * O::kL), s);
    }
    w += B;
  }
  return w;
}

/// out = bias + W [a; b] over rows in blocks of B (B / kL accumulators in
/// registers, one broadcast and B / kL multiply-adds per column); with
/// Sigmoid, out = sigmoid(...) as it leaves the registers.
template <class O, usize B, bool Sigmoid>
VELEST_NN_INLINE void matvec_block(const float* w, usize rows, const float* a, usize ca, const float* b, usize cb,
                                   const float* bias, float* out) noexcept {
  using V = typename O::V;
  constexpr usize kV = B / O::kL;
  for (usize r0 = 0; r0 < rows; r0 += B) {
    V acc[kV];
    for (usize v = 0; v < kV; ++v) {
      acc[v] = O::load(bias + r0 + v * O::kL);
    }
    w = columns<O, B>(w, a, ca, acc);
    w = columns<O, B>(w, b, cb, acc);
    for (usize v = 0; v < kV; ++v) {
      O::store(out + r0 + v * O::kL, Sigmoid ? sigmoid<O>(acc[v]) : acc[v]);
    }
  }
}

template <class O, bool Sigmoid>
VELEST_NN_INLINE void matvec(const float* w, usize rows, usize block, const float* a, usize ca, const float* b,
                             usize cb, const float* bias, float* out) noexcept {
  // Blocks of fewer rows than O::kL lanes do not occur (avx512 takes its ymm
  // kernel for them, kernel_avx512.cpp).
  if constexpr (O::kMaxBlock >= 128) {
    if (block == 128) {
      matvec_block<O, 128, Sigmoid>(w, rows, a, ca, b, cb, bias, out);
      return;
    }
  }
  if constexpr (O::kMaxBlock >= 64) {
    if (block == 64) {
      matvec_block<O, 64, Sigmoid>(w, rows, a, ca, b, cb, bias, out);
      return;
    }
  }
  if (block == 32) {
    matvec_block<O, 32, Sigmoid>(w, rows, a, ca, b, cb, bias, out);
  } else if constexpr (O::kL <= 8) {
    if (block == 16) {
      matvec_block<O, 16, Sigmoid>(w, rows, a, ca, b, cb, bias, out);
    } else {
      matvec_block<O, 8, Sigmoid>(w, rows, a, ca, b, cb, bias, out);
    }
  } else {
    matvec_block<O, 16, Sigmoid>(w, rows, a, ca, b, cb, bias, out);
  }
}

template <class O>
void gru_step(const velest::nn::detail::FloatLayerView& l, const float* x, float* h) noexcept {
  using V = typename O::V;
  constexpr usize kMax = velest::nn::detail::kKernelMaxHidden;
  const usize hs = l.hidden;
  alignas(32) float rz[2 * kMax];
  alignas(32) float n[kMax];
  alignas(32) float nh[kMax];
  matvec<O, true>(l.w_rz, 2 * hs, l.block_rz, x, l.in, h, hs, l.b_rz, rz);
  matvec<O, false>(l.w_nx, hs, l.block_n, x, l.in, nullptr, 0, l.b_nx, n);
  matvec<O, false>(l.w_nh, hs, l.block_n, h, hs, nullptr, 0, l.b_nh, nh);
  const V slope = O::splat(l.slope);
  const V one = O::splat(1.0F);
  for (usize i = 0; i < hs; i += O::kL) {
    V nv = O::madd(O::load(n + i), O::load(rz + i), O::load(nh + i));
    nv = l.tanh ? tanh<O>(nv) : O::leaky(nv, slope);
    const V z = O::load(rz + hs + i);
    O::store(h + i, O::add(O::mul(O::sub(one, z), nv), O::mul(z, O::load(h + i))));
  }
}

/// y[o] = w[o, :] h over `cols` columns, two accumulators; Cols > 0: the
/// column count known at compile time, the loop unrolled (no loop overhead: the
/// head's row is 16 multiply-adds on sse2).
template <class O, usize Cols>
VELEST_NN_INLINE void dense_rows(const float* w, usize rows, usize cols, const float* h, float* y) noexcept {
  using V = typename O::V;
  if constexpr (Cols > 0) {
    cols = Cols;
  }
  for (usize o = 0; o < rows; ++o) {
    V acc0 = O::splat(0.0F);
    V acc1 = O::splat(0.0F);
    usize c = 0;
#pragma GCC unroll 16
    for (; c + 2 * O::kL <= cols; c += 2 * O::kL) {
      acc0 = O::madd(acc0, O::load(w + c), O::load(h + c));
      acc1 = O::madd(acc1, O::load(w + c + O::kL), O::load(h + c + O::kL));
    }
    for (; c < cols; c += O::kL) {
      acc0 = O::madd(acc0, O::load(w + c), O::load(h + c));
    }
    y[o] = O::hsum(O::add(acc0, acc1));
    w += cols;
  }
}

template <class O>
void dense(const float* w, usize rows, usize cols, const float* h, float* y) noexcept {
  if (cols == 64) {  // the paper's network's last hidden size
    dense_rows<O, 64>(w, rows, cols, h, y);
  } else if (cols == 32) {
    dense_rows<O, 32>(w, rows, cols, h, y);
  } else {
    dense_rows<O, 0>(w, rows, cols, h, y);
  }
}
