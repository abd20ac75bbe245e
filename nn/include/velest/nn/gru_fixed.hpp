#pragma once
/// @file
/// Fixed-point GRU network for processors without a fast FPU: int16 weights and
/// activations, int32 accumulation, sigmoid/tanh by table with linear
/// interpolation. Same API and capacities as gru.hpp's GruNetwork, and it loads
/// the same weights file: the weights are quantised at load time.
///
///   velest::nn::FixedGruNetwork<MaxIn, MaxOut, H1, H2, ...>
///
/// Number formats:
/// - normalised inputs x and hidden states h: int16, Q3.12 for tanh models
///   (saturating at +-8), Q5.10 for leaky-ReLU models (whose h is unbounded;
///   +-32); pre-activations: int32 Q3.12;
/// - gates r, z and the tables' outputs: Q0.15;
/// - weights: int16 with a power-of-two scale per matrix (r|z, candidate-input,
///   candidate-recurrent, dense), the largest 2^f for which every weight fits
///   int16 AND every row's sum |w| * 2^f * 2^15 fits int32, so the int32
///   accumulators cannot overflow for ANY int16 activations (a model whose
///   weights are too large for that is refused at load);
/// - sigmoid and tanh: 512 segments over [-8, 8), value and slope in one int32
///   per segment (interpolation error below 1e-4);
/// - the float normalisation of inputs and outputs stays at the boundary (13
///   float operations per step in, 5 out: the app's signals are floats anyway).
///
/// Layout: like the float network, r and z fused, rows in blocks of 64 (AVX2)
/// or 32, but columns in PAIRS: one 16-lane int16 vector holds 8 rows x 2
/// columns interleaved, so one multiply-add-pairs instruction (AVX2 vpmaddwd)
/// does 16 multiply-accumulates into 8 int32 lanes.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string_view>

#include "velest/nn/features.hpp"
#include "velest/nn/gru.hpp"
#include "velest/nn/simd.hpp"
#include "velest/nn/uncertainty.hpp"
#include "velest/nn/weights.hpp"
#include "velest/platform/realtime.hpp"

namespace velest::nn {

namespace fixed {

using simd::v8i;
using v16s = std::int16_t __attribute__((vector_size(32)));
using v8s = std::int16_t __attribute__((vector_size(16)));

inline constexpr int kPreFrac = 12;                      ///< Q3.12 pre-activations (the tables' input)
inline constexpr int kTanhActFrac = 12;                  ///< Q3.12 x and h for tanh models (|h| < 1)
inline constexpr int kLeakyActFrac = 10;                 ///< Q5.10 x and h for leaky-ReLU models (h unbounded)
inline constexpr int kGateFrac = 15;                     ///< Q0.15 gates
inline constexpr int kTableSegments = 512;               ///< over [-8, 8): 1/32 wide
inline constexpr int kTableShift = 16 - 9;               ///< Q12 input + 32768 -> segment index
using Table = std::array<std::int32_t, kTableSegments>;  ///< (value << 16) | (slope & 0xFFFF), Q15

/// The sigmoid and tanh tables (built on first use: call at start-up; the
/// networks' load() does).
struct Tables {
  Table sigmoid;
  Table tanh;
};
const Tables& tables() noexcept;

/// Largest 2^f (f in [1, 15]) for which `max_abs * 2^f` fits int16 and
/// `max_row_l1 * 2^f * 2^15` fits int32; nullopt when no f >= 1 does.
std::optional<int> weight_frac_bits(float max_abs, float max_row_l1) noexcept;

VELEST_NN_INLINE void clamp(v8i& v, std::int32_t lo, std::int32_t hi) noexcept {
  v = v < lo ? v8i{} + lo : v;
  v = v > hi ? v8i{} + hi : v;
}

/// v = table(v): Q12 int32 in (clamped to [-8, 8)), Q15 out.
VELEST_NN_INLINE void lookup(const Table& t, v8i& v) noexcept {
  clamp(v, -32768, 32767);
  const v8i u = v + 32768;
  const v8i idx = u >> kTableShift;
  const v8i frac = u & ((1 << kTableShift) - 1);
#if defined(__AVX2__)
  const v8i all = {-1, -1, -1, -1, -1, -1, -1, -1};
  const v8i e = __builtin_ia32_gathersiv8si(v8i{}, t.data(), idx, all, 4);
#else
  v8i e;
  for (std::size_t k = 0; k < 8; ++k) {
    e[k] = t[static_cast<std::size_t>(idx[k])];
  }
#endif
  const v8i value = e >> 16;
  const v8i slope = (e << 16) >> 16;
  v = value + ((slope * frac + (1 << (kTableShift - 1))) >> kTableShift);
}

/// acc += pairwise products: lanes 2k, 2k+1 of w times lanes 2k, 2k+1 of x, summed into lane k.
VELEST_NN_INLINE void madd(const v16s& w, const v16s& x, v8i& acc) noexcept {
#if defined(__AVX2__)
  acc += __builtin_ia32_pmaddwd256(w, x);
#else
  const v8i we = __builtin_convertvector(__builtin_shufflevector(w, w, 0, 2, 4, 6, 8, 10, 12, 14), v8i);
  const v8i wo = __builtin_convertvector(__builtin_shufflevector(w, w, 1, 3, 5, 7, 9, 11, 13, 15), v8i);
  const v8i xe = __builtin_convertvector(__builtin_shufflevector(x, x, 0, 2, 4, 6, 8, 10, 12, 14), v8i);
  const v8i xo = __builtin_convertvector(__builtin_shufflevector(x, x, 1, 3, 5, 7, 9, 11, 13, 15), v8i);
  acc += we * xe + wo * xo;
#endif
}

/// int16 matrix [Rows x Cols] (Cols even) packed in row blocks, columns in pairs.
template <std::size_t Rows, std::size_t Cols>
struct PackedMatrix {
  static_assert(Rows % 8 == 0 && Cols % 2 == 0);
  static constexpr std::size_t kB = detail::block_rows(Rows);
  static constexpr std::size_t kV = kB / 8;
  static constexpr std::size_t kBlocks = Rows / kB;
  std::array<v16s, Rows / 8 * Cols / 2> w{};
  int frac = 0;  ///< weights are w * 2^frac

  void set(std::size_t row, std::size_t col, std::int16_t value) noexcept {
    const std::size_t blk = row / kB;
    const std::size_t r = row % kB;
    w[(blk * (Cols / 2) + col / 2) * kV + r / 8][(r % 8) * 2 + col % 2] = value;
  }
};

/// Columns c, c+1 of an int16 activation vector as one int32 lane pattern.
VELEST_NN_INLINE void pair(const std::int16_t* a, std::size_t c, v16s& out) noexcept {
  std::int32_t p = 0;
  __builtin_memcpy(&p, a + c, sizeof p);
  out = __builtin_bit_cast(v16s, v8i{} + p);
}

/// out[r] = bias[r] + (W[:, 0:C1] a + W[:, C1:] b) in Q12, rounded; a and b
/// are int16 activations in Q(act_frac); the weights' scale leaves a right
/// shift of shift = frac + act_frac - 12 >= 1 (checked at load).
template <std::size_t Rows, std::size_t C1, std::size_t C2>
VELEST_NN_INLINE void matvec(const PackedMatrix<Rows, C1 + C2>& m, int shift, const std::int16_t* a,
                             const std::int16_t* b, const v8i* bias, v8i* out) noexcept {
  using M = PackedMatrix<Rows, C1 + C2>;
  constexpr std::size_t kV = M::kV;
  const v16s* w = m.w.data();
  const std::int32_t half = std::int32_t{1} << (shift - 1);
  for (std::size_t blk = 0; blk < M::kBlocks; ++blk) {
    v8i acc[kV];
    for (std::size_t v = 0; v < kV; ++v) {
      acc[v] = v8i{} + half;
    }
#pragma GCC unroll 8
    for (std::size_t c = 0; c < C1 / 2; ++c) {
      v16s s;
      pair(a, 2 * c, s);
      for (std::size_t v = 0; v < kV; ++v) {
        madd(w[v], s, acc[v]);
      }
      w += kV;
    }
#pragma GCC unroll 8
    for (std::size_t c = 0; c < C2 / 2; ++c) {
      v16s s;
      pair(b, 2 * c, s);
      for (std::size_t v = 0; v < kV; ++v) {
        madd(w[v], s, acc[v]);
      }
      w += kV;
    }
    for (std::size_t v = 0; v < kV; ++v) {
      out[blk * kV + v] = (acc[v] >> shift) + bias[blk * kV + v];
    }
  }
}

/// 8 int32 lanes -> 8 saturated int16 at dst.
VELEST_NN_INLINE void store_q12(const v8i& v, std::int16_t* dst) noexcept {
  v8i c = v;
  clamp(c, -32767, 32767);
  const v8s s = __builtin_convertvector(c, v8s);
  __builtin_memcpy(dst, &s, sizeof s);
}

/// 8 int16 at src -> 8 int32 lanes.
VELEST_NN_INLINE void load_q12(const std::int16_t* src, v8i& v) noexcept {
  v8s s;
  __builtin_memcpy(&s, src, sizeof s);
  v = __builtin_convertvector(s, v8i);
}

std::int16_t quantize(float v, int frac) noexcept;

/// One fixed-point GRU layer, input capacity In (padded to even), hidden H.
template <std::size_t In, std::size_t H>
class GruLayer {
 public:
  static_assert(H % 8 == 0);
  static constexpr std::size_t kIn = In + In % 2;
  static constexpr std::size_t kHidden = H;
  static constexpr std::size_t kHV = H / 8;

  /// Quantises a layer; false when its weights are too large for the formats.
  bool load(const GruLayerWeights& l, Activation act, float slope) noexcept {
    *this = GruLayer{};
    act_ = act;
    act_frac_ = act == Activation::tanh ? kTanhActFrac : kLeakyActFrac;
    slope_q15_ = static_cast<std::int32_t>(std::lround(slope * 32768.0F));
    const std::size_t hs = l.hidden_size;
    const std::size_t is = l.input_size;
    float max_rz = 0.0F, l1_rz = 0.0F, max_nx = 0.0F, l1_nx = 0.0F, max_nh = 0.0F, l1_nh = 0.0F;
    for (std::size_t row = 0; row < 3 * hs; ++row) {
      float sx = 0.0F, sh = 0.0F, mx = 0.0F, mh = 0.0F;
      for (std::size_t c = 0; c < is; ++c) {
        sx += std::fabs(l.w_ih[row * is + c]);
        mx = std::max(mx, std::fabs(l.w_ih[row * is + c]));
      }
      for (std::size_t c = 0; c < hs; ++c) {
        sh += std::fabs(l.w_hh[row * hs + c]);
        mh = std::max(mh, std::fabs(l.w_hh[row * hs + c]));
      }
      if (row < 2 * hs) {
        max_rz = std::max({max_rz, mx, mh});
        l1_rz = std::max(l1_rz, sx + sh);
      } else {
        max_nx = std::max(max_nx, mx);
        l1_nx = std::max(l1_nx, sx);
        max_nh = std::max(max_nh, mh);
        l1_nh = std::max(l1_nh, sh);
      }
    }
    const auto frz = weight_frac_bits(max_rz, l1_rz);
    const auto fnx = weight_frac_bits(max_nx, l1_nx);
    const auto fnh = weight_frac_bits(max_nh, l1_nh);
    const int min_frac = kPreFrac - act_frac_ + 1;  // shifts of at least 1
    if (!frz || !fnx || !fnh || *frz < min_frac || *fnx < min_frac || *fnh < min_frac) {
      return false;
    }
    rz_.frac = *frz;
    nx_.frac = *fnx;
    nh_.frac = *fnh;
    constexpr float kAct = 1 << kPreFrac;  // biases are added to Q12 pre-activations
    for (std::size_t g = 0; g < 3; ++g) {
      for (std::size_t j = 0; j < hs; ++j) {
        const std::size_t src = g * hs + j;
        for (std::size_t c = 0; c < is; ++c) {
          const float v = l.w_ih[src * is + c];
          if (g < 2) {
            rz_.set(g * H + j, c, quantize(v, rz_.frac));
          } else {
            nx_.set(j, c, quantize(v, nx_.frac));
          }
        }
        for (std::size_t c = 0; c < hs; ++c) {
          const float v = l.w_hh[src * hs + c];
          if (g < 2) {
            rz_.set(g * H + j, kIn + c, quantize(v, rz_.frac));
          } else {
            nh_.set(j, c, quantize(v, nh_.frac));
          }
        }
        const auto q = [&](float v) { return static_cast<std::int32_t>(std::lround(v * kAct)); };
        if (g < 2) {
          b_rz_[(g * H + j) / 8][(g * H + j) % 8] = q(l.b_ih[src] + l.b_hh[src]);
        } else {
          b_nx_[j / 8][j % 8] = q(l.b_ih[src]);
          b_nh_[j / 8][j % 8] = q(l.b_hh[src]);
        }
      }
    }
    tables_ = &tables();
    return true;
  }

  VELEST_RT void reset() noexcept { h_.fill(0); }

  /// h = GRU(x, h); x: kIn Q12 activations.
  VELEST_RT void step(const std::int16_t* x) noexcept {
    v8i rz[2 * kHV];
    v8i n[kHV];
    v8i nh[kHV];
    const int a = act_frac_;
    matvec<2 * H, kIn, H>(rz_, rz_.frac + a - kPreFrac, x, h_.data(), b_rz_.data(), rz);
    for (auto& v : rz) {
      lookup(tables_->sigmoid, v);  // Q12 -> Q15
    }
    matvec<H, kIn, 0>(nx_, nx_.frac + a - kPreFrac, x, nullptr, b_nx_.data(), n);
    matvec<H, H, 0>(nh_, nh_.frac + a - kPreFrac, h_.data(), nullptr, b_nh_.data(), nh);
    for (std::size_t v = 0; v < kHV; ++v) {
      v8i rh = nh[v];
      clamp(rh, -65535, 65535);
      n[v] = n[v] + ((rz[v] * rh + (1 << (kGateFrac - 1))) >> kGateFrac);  // Q12
    }
    if (act_ == Activation::tanh) {
      const int sh = kGateFrac - a;  // Q15 -> Q(a)
      for (auto& v : n) {
        lookup(tables_->tanh, v);
        v = (v + (1 << (sh - 1))) >> sh;
      }
    } else {
      const int sh = kPreFrac - a;  // Q12 -> Q(a), sh >= 1
      for (auto& v : n) {
        clamp(v, -65535, 65535);
        v = v >= 0 ? v : (v * slope_q15_ + (1 << 14)) >> 15;
        v = (v + (1 << (sh - 1))) >> sh;
      }
    }
    for (std::size_t v = 0; v < kHV; ++v) {
      v8i hv;
      load_q12(&h_[v * 8], hv);
      v8i nv = n[v];
      clamp(nv, -32767, 32767);
      const v8i z = rz[kHV + v];
      hv = nv + ((z * (hv - nv) + (1 << (kGateFrac - 1))) >> kGateFrac);  // (1 - z) n + z h
      store_q12(hv, &h_[v * 8]);
    }
  }

  [[nodiscard]] const std::int16_t* h() const noexcept { return h_.data(); }
  [[nodiscard]] int act_frac() const noexcept { return act_frac_; }

 private:
  PackedMatrix<2 * H, kIn + H> rz_;
  PackedMatrix<H, kIn> nx_;
  PackedMatrix<H, H> nh_;
  std::array<v8i, 2 * kHV> b_rz_{};  ///< Q12
  std::array<v8i, kHV> b_nx_{};
  std::array<v8i, kHV> b_nh_{};
  alignas(32) std::array<std::int16_t, H> h_{};
  const Tables* tables_ = nullptr;
  Activation act_ = Activation::tanh;
  int act_frac_ = kTanhActFrac;
  std::int32_t slope_q15_ = 0;
};

template <std::size_t In, std::size_t... Hs>
struct LayerChain;

template <std::size_t In>
struct LayerChain<In> {
  static constexpr std::size_t kOut = In;
  bool load(const ModelSpec& /*spec*/, std::size_t /*depth*/) noexcept { return true; }
  VELEST_RT void reset() noexcept {}
  VELEST_RT const std::int16_t* step(const std::int16_t* x) noexcept { return x; }
  [[nodiscard]] const std::int16_t* last_h() const noexcept { return nullptr; }
};

template <std::size_t In, std::size_t H, std::size_t... Rest>
struct LayerChain<In, H, Rest...> {
  static constexpr std::size_t kOut = LayerChain<H, Rest...>::kOut;
  GruLayer<In, H> layer;
  LayerChain<H, Rest...> rest;
  bool load(const ModelSpec& spec, std::size_t depth) noexcept {
    return layer.load(spec.layers[depth], spec.activation, spec.leaky_slope) && rest.load(spec, depth + 1);
  }
  VELEST_RT void reset() noexcept {
    layer.reset();
    rest.reset();
  }
  VELEST_RT const std::int16_t* step(const std::int16_t* x) noexcept {
    layer.step(x);
    return rest.step(layer.h());
  }
  /// The last layer's hidden state.
  [[nodiscard]] const std::int16_t* last_h() const noexcept {
    if constexpr (sizeof...(Rest) == 0) {
      return layer.h();
    } else {
      return rest.last_h();
    }
  }
};

}  // namespace fixed

template <std::size_t MaxIn, std::size_t MaxOut, std::size_t... Hidden>
class FixedGruNetwork {  // NOLINT(clang-analyzer-optin.performance.Padding): 32 B of 60 kB at 19 inputs
 public:
  static_assert(sizeof...(Hidden) >= 1 && sizeof...(Hidden) <= kMaxLayers);
  static_assert(MaxIn >= 1 && MaxIn <= kSignalCount && MaxOut >= 1 && MaxOut <= kOutputCount);
  static constexpr std::size_t kMaxIn = MaxIn;
  static constexpr std::size_t kMaxOut = MaxOut;
  static constexpr std::array<std::size_t, sizeof...(Hidden)> kHidden{Hidden...};
  static constexpr std::size_t kInPad = detail::round_up(MaxIn, 2);
  using Chain = fixed::LayerChain<MaxIn, Hidden...>;
  static constexpr std::size_t kLastHidden = Chain::kOut;
  static constexpr std::size_t kDenseV = detail::round_up(kLastHidden, 16) / 16;

  [[nodiscard]] std::optional<LoadError> load(const ModelSpec& spec, std::string_view origin) noexcept {
    loaded_ = false;
    if (auto e = detail::check_architecture(spec, MaxIn, MaxOut, kHidden, origin)) {
      return e;
    }
    if (!chain_.load(spec, 0)) {
      return LoadError{LoadErrorCode::bad_value,
                       std::string{origin} +
                           ": weights too large for the fixed-point formats (a row's "
                           "sum |w| must stay below 2^15 / 2^(13 - activation fraction bits))"};
    }
    n_in_ = spec.inputs.size();
    n_out_ = spec.outputs.size();
    std::copy(spec.inputs.begin(), spec.inputs.end(), inputs_.begin());
    std::copy(spec.outputs.begin(), spec.outputs.end(), outputs_.begin());
    for (std::size_t i = 0; i < n_in_; ++i) {
      mean_[i] = spec.input_mean[i];
      std_[i] = spec.input_std[i];
    }
    const std::size_t hs = spec.layers.back().hidden_size;
    float max_abs = 0.0F;
    float max_l1 = 0.0F;
    for (std::size_t o = 0; o < n_out_; ++o) {
      float l1 = 0.0F;
      for (std::size_t c = 0; c < hs; ++c) {
        max_abs = std::max(max_abs, std::fabs(spec.dense_w[o * hs + c]));
        l1 += std::fabs(spec.dense_w[o * hs + c]);
      }
      max_l1 = std::max(max_l1, l1);
    }
    act_frac_ = spec.activation == Activation::tanh ? fixed::kTanhActFrac : fixed::kLeakyActFrac;
    const auto f = fixed::weight_frac_bits(max_abs, max_l1);
    if (!f) {
      return LoadError{LoadErrorCode::bad_value, std::string{origin} + ": dense weights too large for fixed point"};
    }
    dense_scale_ = 1.0F / static_cast<float>(std::int64_t{1} << (act_frac_ + *f));
    dense_ = {};
    for (std::size_t o = 0; o < n_out_; ++o) {
      for (std::size_t c = 0; c < hs; ++c) {
        dense_[o * kDenseV + c / 16][c % 16] = fixed::quantize(spec.dense_w[o * hs + c], *f);
      }
      dense_b_[o] = spec.dense_b[o];
      out_mean_[o] = spec.output_mean[o];
      out_std_[o] = spec.output_std[o];
    }
    sample_rate_hz_ = spec.sample_rate_hz;
    variance_.load(spec);
    range_.load(spec);
    loaded_ = true;
    reset();
    return std::nullopt;
  }

  VELEST_RT void reset() noexcept { chain_.reset(); }

  /// As GruNetwork::forward: false (state kept) for a non-finite input.
  [[nodiscard]] VELEST_RT bool forward(const std::array<float, MaxIn>& raw, std::array<float, MaxOut>& out) noexcept {
    if (!loaded_) {
      return false;
    }
    alignas(32) std::array<std::int16_t, kInPad> x{};
    for (std::size_t i = 0; i < n_in_; ++i) {
      const float xn = (raw[i] - mean_[i]) / std_[i];
      if (!std::isfinite(xn)) {
        return false;
      }
      const float q = std::clamp(xn * static_cast<float>(1 << act_frac_), -32767.0F, 32767.0F);
      x[i] = static_cast<std::int16_t>(std::lrint(q));
    }
    const std::int16_t* h = chain_.step(x.data());
    std::array<fixed::v16s, kDenseV> hv{};
    __builtin_memcpy(hv.data(), h, kLastHidden * sizeof(std::int16_t));
    for (std::size_t o = 0; o < n_out_; ++o) {
      fixed::v8i acc{};
      for (std::size_t v = 0; v < kDenseV; ++v) {
        fixed::madd(dense_[o * kDenseV + v], hv[v], acc);
      }
      const std::int32_t sum = ((acc[0] + acc[4]) + (acc[1] + acc[5])) + ((acc[2] + acc[6]) + (acc[3] + acc[7]));
      out[o] = (static_cast<float>(sum) * dense_scale_ + dense_b_[o]) * out_std_[o] + out_mean_[o];
    }
    return true;
  }

  [[nodiscard]] VELEST_RT bool step(const SignalFrame& frame, std::array<float, kOutputCount>& by_output) noexcept {
    std::array<float, MaxIn> raw{};
    for (std::size_t i = 0; i < n_in_; ++i) {
      raw[i] = frame[index(inputs_[i])];
    }
    std::array<float, MaxOut> y{};
    if (!forward(raw, y)) {
      return false;
    }
    for (std::size_t o = 0; o < n_out_; ++o) {
      by_output[index(outputs_[o])] = y[o];
    }
    return true;
  }

  /// As GruNetwork::variance: the variance head on the dequantised hidden state.
  VELEST_RT void variance(std::array<float, MaxOut>& var) const noexcept {
    variance_.evaluate(chain_.last_h(), act_frac_, var);
  }
  VELEST_RT void variance_by_output(std::array<float, kOutputCount>& by_output) const noexcept {
    std::array<float, MaxOut> v{};
    variance(v);
    for (std::size_t o = 0; o < n_out_; ++o) {
      by_output[index(outputs_[o])] = v[o];
    }
  }
  /// As GruNetwork::outside_training_range.
  [[nodiscard]] VELEST_RT std::optional<Signal> outside_training_range(const SignalFrame& frame,
                                                                       float margin) const noexcept {
    std::array<float, MaxIn> raw{};
    for (std::size_t i = 0; i < n_in_; ++i) {
      raw[i] = frame[index(inputs_[i])];
    }
    const int i = range_.first_outside(raw, margin);
    return i < 0 ? std::nullopt : std::optional<Signal>{inputs_[static_cast<std::size_t>(i)]};
  }

  [[nodiscard]] bool has_variance() const noexcept { return variance_.present(); }
  [[nodiscard]] bool has_input_ranges() const noexcept { return range_.known(); }
  [[nodiscard]] bool loaded() const noexcept { return loaded_; }
  [[nodiscard]] std::span<const Signal> inputs() const noexcept { return {inputs_.data(), n_in_}; }
  [[nodiscard]] std::span<const Output> outputs() const noexcept { return {outputs_.data(), n_out_}; }
  [[nodiscard]] float sample_rate_hz() const noexcept { return sample_rate_hz_; }

 private:
  Chain chain_;
  VarianceHead<MaxOut, kLastHidden> variance_;
  std::array<fixed::v16s, MaxOut * kDenseV> dense_{};  ///< row-major [o][h], zero-padded to 16
  float dense_scale_ = 0.0F;
  int act_frac_ = fixed::kTanhActFrac;
  std::array<float, MaxOut> dense_b_{}, out_mean_{}, out_std_{};
  std::array<float, MaxIn> mean_{}, std_{};
  std::array<Signal, MaxIn> inputs_{};
  std::array<Output, MaxOut> outputs_{};
  std::size_t n_in_ = 0, n_out_ = 0;
  float sample_rate_hz_ = 0.0F;
  bool loaded_ = false;
  InputRange<MaxIn> range_;
};

using FixedRnn1 = FixedGruNetwork<13, 5, 64>;
using FixedRnn2 = FixedGruNetwork<13, 5, 32, 32>;

}  // namespace velest::nn
