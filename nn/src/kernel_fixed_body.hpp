#pragma once
// The fixed-point vector kernels' body over an instruction set's integer
// operations `O` (kernel_sse2.cpp, kernel_avx2.cpp): O::VI (int32 lanes),
// O::VS (int16 lanes, twice as many), O::kL (int32 lanes), O::VA (a matvec
// accumulator of kL rows: VI, or wider where partial sums are added at the
// end) with acc_init(half) and acc_finish(acc) -> VI, loadi/storei
// (int32), loads (int16 pairs of kL rows, aligned), pair (columns c, c+1 of an
// int16 vector in every int32 lane), madd (VA + multiply-add pairs: pmaddwd),
// maddi (VI + multiply-add pairs, for the dense head),
// load16 (kL int16 -> int32), store16 (kL int32 already within int16 -> int16),
// gather (kL table entries), mul_lo16 (a * b where b's lanes are 0..32767
// and a's low 16 bits are the signed factor: pmaddwd again).
// Included inside an anonymous namespace after kernel_body.hpp; integer
// arithmetic only, so that every kernel gives the reference's bits.

template <class O>
VELEST_NN_INLINE typename O::VI clamp(typename O::VI v, int lo, int hi) noexcept {
  using VI = typename O::VI;
  const VI l = O::spliti(lo);
  const VI h = O::spliti(hi);
  v = v < l ? l : v;
  return v > h ? h : v;
}

/// Table lookup with linear interpolation: Q12 in (clamped to [-8, 8)), Q15 out.
template <class O>
VELEST_NN_INLINE typename O::VI lookup(const std::int32_t* table, typename O::VI v) noexcept {
  using VI = typename O::VI;
  using velest::nn::detail::kFixedTableShift;
  const VI u = clamp<O>(v, -32768, 32767) + 32768;
  const VI e = O::gather(table, u >> kFixedTableShift);
  const VI frac = u & ((1 << kFixedTableShift) - 1);
  return (e >> 16) + ((O::mul_lo16(e, frac) + (1 << (kFixedTableShift - 1))) >> kFixedTableShift);
}

template <class O, usize B>
VELEST_NN_INLINE const std::int16_t* fixed_columns(const std::int16_t* w, const std::int16_t* a, usize n,
                                                   typename O::VA* acc) noexcept {
  using VS = typename O::VS;
  constexpr usize kV = B / O::kL;
#pragma GCC unroll 4
  for (usize c = 0; c < n; c += 2) {
    const VS p = O::pair(a + c);
    for (usize v = 0; v < kV; ++v) {
      acc[v] = O::madd(acc[v], O::loads(w + v * 2 * O::kL), p);
    }
    w += 2 * B;
  }
  return w;
}

/// out = ((W [a; b] + 2^(shift-1)) >> shift) + bias, in blocks of B rows.
template <class O, usize B>
VELEST_NN_INLINE void fixed_matvec_block(const std::int16_t* w, usize rows, const std::int16_t* a, usize ca,
                                         const std::int16_t* b, usize cb, int shift, const std::int32_t* bias,
                                         std::int32_t* out) noexcept {
  using VA = typename O::VA;
  constexpr usize kV = B / O::kL;
  const VA half = O::acc_init(1 << (shift - 1));
  for (usize r0 = 0; r0 < rows; r0 += B) {
    VA acc[kV];
    for (usize v = 0; v < kV; ++v) {
      acc[v] = half;
    }
    w = fixed_columns<O, B>(w, a, ca, acc);
    w = fixed_columns<O, B>(w, b, cb, acc);
    for (usize v = 0; v < kV; ++v) {
      O::storei(out + r0 + v * O::kL, (O::acc_finish(acc[v]) >> shift) + O::loadi(bias + r0 + v * O::kL));
    }
  }
}

template <class O>
VELEST_NN_INLINE void fixed_matvec(const std::int16_t* w, usize rows, usize block, const std::int16_t* a, usize ca,
                                   const std::int16_t* b, usize cb, int shift, const std::int32_t* bias,
                                   std::int32_t* out) noexcept {
  if constexpr (O::kMaxBlock >= 128) {
    if (block == 128) {
      fixed_matvec_block<O, 128>(w, rows, a, ca, b, cb, shift, bias, out);
      return;
    }
  }
  if constexpr (O::kMaxBlock >= 64) {
    if (block == 64) {
      fixed_matvec_block<O, 64>(w, rows, a, ca, b, cb, shift, bias, out);
      return;
    }
  }
  if (block == 32) {
    fixed_matvec_block<O, 32>(w, rows, a, ca, b, cb, shift, bias, out);
  } else if constexpr (O::kL <= 8) {
    if (block == 16) {
      fixed_matvec_block<O, 16>(w, rows, a, ca, b, cb, shift, bias, out);
    } else {
      fixed_matvec_block<O, 8>(w, rows, a, ca, b, cb, shift, bias, out);
    }
  } else {
    fixed_matvec_block<O, 16>(w, rows, a, ca, b, cb, shift, bias, out);
  }
}

template <class O>
void fixed_gru_step(const velest::nn::detail::FixedLayerView& l, const std::int16_t* x, std::int16_t* h) noexcept {
  using VI = typename O::VI;
  using velest::nn::detail::kFixedGateFrac;
  using velest::nn::detail::kFixedPreFrac;
  constexpr usize kMax = velest::nn::detail::kKernelMaxHidden;
  constexpr int kHalfGate = 1 << (kFixedGateFrac - 1);
  const usize hs = l.hidden;
  alignas(32) std::int32_t rz[2 * kMax];
  alignas(32) std::int32_t n[kMax];
  alignas(32) std::int32_t nh[kMax];
  fixed_matvec<O>(l.w_rz, 2 * hs, l.block_rz, x, l.in, h, hs, l.shift_rz, l.b_rz, rz);
  fixed_matvec<O>(l.w_nx, hs, l.block_n, x, l.in, nullptr, 0, l.shift_nx, l.b_nx, n);
  fixed_matvec<O>(l.w_nh, hs, l.block_n, h, hs, nullptr, 0, l.shift_nh, l.b_nh, nh);
  for (usize i = 0; i < 2 * hs; i += O::kL) {
    O::storei(rz + i, lookup<O>(l.sigmoid, O::loadi(rz + i)));
  }
  const VI slope = O::spliti(l.slope_q15);
  for (usize i = 0; i < hs; i += O::kL) {
    const VI r = O::loadi(rz + i);
    VI v = O::loadi(n + i) + ((r * clamp<O>(O::loadi(nh + i), -65535, 65535) + kHalfGate) >> kFixedGateFrac);
    if (l.tanh) {
      const int sh = kFixedGateFrac - l.act_frac;
      v = (lookup<O>(l.tanh_table, v) + (1 << (sh - 1))) >> sh;
    } else {
      const int sh = kFixedPreFrac - l.act_frac;
      v = clamp<O>(v, -65535, 65535);
      v = v >= O::spliti(0) ? v : (v * slope + kHalfGate) >> kFixedGateFrac;
      v = (v + (1 << (sh - 1))) >> sh;
    }
    v = clamp<O>(v, -32767, 32767);
    const VI z = O::loadi(rz + hs + i);
    const VI hv = v + ((z * (O::load16(h + i) - v) + kHalfGate) >> kFixedGateFrac);
    O::store16(h + i, clamp<O>(hv, -32767, 32767));
  }
}

template <class O>
void fixed_dense(const std::int16_t* w, usize rows, usize cols, const std::int16_t* h, std::int32_t* y) noexcept {
  using VI = typename O::VI;
  for (usize o = 0; o < rows; ++o) {
    VI acc = O::spliti(0);
    for (usize c = 0; c < cols; c += 2 * O::kL) {
      acc = O::maddi(acc, O::loads(w + c), O::loads(h + c));
    }
    y[o] = O::hsumi(acc);
    w += cols;
  }
}
