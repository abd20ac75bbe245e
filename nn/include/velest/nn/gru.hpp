#pragma once
/// @file
/// Float GRU network for the 200 Hz loop: GRU layers (shapes as template
/// parameters) and a dense head, with input and output normalisation.
///
///   velest::nn::GruNetwork<MaxIn, MaxOut, H1, H2, ...>
///
/// MaxIn/MaxOut and each H are capacities: a weights file with fewer inputs,
/// fewer outputs or smaller layers runs unchanged, its weights zero-padded
/// (a padded hidden unit starts at 0 and stays exactly 0: r = z = 1/2,
/// n = g(0) = 0). The number of layers must match. Rnn1 and Rnn2 below are the
/// paper's two networks.
///
/// Storage is inside the object (about 62 KB for Rnn1): declare it static
/// (or as a member of a static object); call load() once at start-up, then
/// step()/forward() from the cyclic path. forward() is allocation-free and
/// noexcept.
///
/// Memory layout: per layer, one contiguous 32-byte-aligned block of packed
/// weights. The r and z gates are fused into one matrix-vector product over
/// the concatenated [x; h]; the candidate's input and recurrent parts stay
/// separate because r multiplies only the recurrent part. Rows are packed in
/// blocks of up to 64 (eight 8-lane vectors kept in registers; 32 without AVX) with the
/// columns of a block contiguous, so the inner loop is one broadcast and eight
/// multiply-adds per column, reading the weights once, in order.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "velest/nn/features.hpp"
#include "velest/nn/simd.hpp"
#include "velest/nn/uncertainty.hpp"
#include "velest/nn/weights.hpp"
#include "velest/platform/realtime.hpp"

namespace velest::nn {

namespace detail {

using simd::kLanes;
using simd::v8f;
using simd::v8i;

/// Sum of the eight lanes, pairwise.
VELEST_NN_INLINE float sum_lanes(const v8f& v) noexcept {
  return ((v[0] + v[4]) + (v[1] + v[5])) + ((v[2] + v[6]) + (v[3] + v[7]));
}

/// For a vector whose lanes are each 0 or NaN: true when none is NaN.
VELEST_NN_INLINE bool all_zero(const v8f& v) noexcept { return sum_lanes(v) == 0.0F; }

[[nodiscard]] constexpr std::size_t round_up(std::size_t n, std::size_t m) noexcept { return (n + m - 1) / m * m; }

/// Widest row block: eight accumulators where a vector is one register (AVX:
/// 8 x 8 lanes, which also hides the add latency), four where it is two
/// (SSE, NEON: 8 registers of accumulators out of 16).
#if defined(__AVX__)
inline constexpr std::size_t kMaxBlockRows = 64;
#else
inline constexpr std::size_t kMaxBlockRows = 32;
#endif

/// Rows per block: the largest of kMaxBlockRows, 32, 16, 8 that divides n.
[[nodiscard]] constexpr std::size_t block_rows(std::size_t n) noexcept {
  for (std::size_t b = kMaxBlockRows; b > 8; b /= 2) {
    if (n % b == 0) {
      return b;
    }
  }
  return 8;
}

/// Dense packed matrix [Rows x Cols] in row blocks of B (B/8 vectors per column).
template <std::size_t Rows, std::size_t Cols>
struct PackedMatrix {
  static_assert(Rows % kLanes == 0);
  static constexpr std::size_t kB = block_rows(Rows);
  static constexpr std::size_t kV = kB / kLanes;
  static constexpr std::size_t kBlocks = Rows / kB;
  std::array<v8f, Rows / kLanes * Cols> w{};

  /// Sets element (row, col).
  void set(std::size_t row, std::size_t col, float value) noexcept {
    const std::size_t blk = row / kB;
    const std::size_t r = row % kB;
    w[(blk * Cols + col) * kV + r / kLanes][r % kLanes] = value;
  }
};

/// out[block rows] = bias + W[:, 0:C1] * a + W[:, C1:C1+C2] * b for every block.
template <std::size_t Rows, std::size_t C1, std::size_t C2>
VELEST_NN_INLINE void matvec(const PackedMatrix<Rows, C1 + C2>& m, const float* a, const float* b, const v8f* bias,
                             v8f* out) noexcept {
  using M = PackedMatrix<Rows, C1 + C2>;
  constexpr std::size_t kV = M::kV;
  const v8f* w = m.w.data();
  for (std::size_t blk = 0; blk < M::kBlocks; ++blk) {
    v8f acc[kV];
    for (std::size_t v = 0; v < kV; ++v) {
      acc[v] = bias[blk * kV + v];
    }
#pragma GCC unroll 16
    for (std::size_t c = 0; c < C1; ++c) {
      const float s = a[c];
      for (std::size_t v = 0; v < kV; ++v) {
        acc[v] += w[v] * s;
      }
      w += kV;
    }
#pragma GCC unroll 8
    for (std::size_t c = 0; c < C2; ++c) {
      const float s = b[c];
      for (std::size_t v = 0; v < kV; ++v) {
        acc[v] += w[v] * s;
      }
      w += kV;
    }
    for (std::size_t v = 0; v < kV; ++v) {
      out[blk * kV + v] = acc[v];
    }
  }
}

/// One GRU layer with input capacity In and hidden capacity H (H % 8 == 0).
template <std::size_t In, std::size_t H>
class GruLayer {
 public:
  static_assert(H % kLanes == 0, "hidden size must be a multiple of 8");
  static constexpr std::size_t kIn = In;
  static constexpr std::size_t kHidden = H;
  static constexpr std::size_t kHV = H / kLanes;

  /// Copies (zero-padded) weights in; the spec's sizes must fit (checked by the caller).
  void load(const GruLayerWeights& l, Activation act, float slope) noexcept {
    *this = GruLayer{};
    act_ = act;
    slope_ = slope;
    const std::size_t hs = l.hidden_size;
    const std::size_t is = l.input_size;
    auto bias = [](std::array<v8f, 2 * kHV>& dst, std::size_t row, float v) { dst[row / kLanes][row % kLanes] = v; };
    for (std::size_t g = 0; g < 3; ++g) {
      for (std::size_t j = 0; j < hs; ++j) {
        const std::size_t src = g * hs + j;  // PyTorch row: gate g, unit j
        for (std::size_t c = 0; c < is; ++c) {
          const float v = l.w_ih[src * is + c];
          if (g < 2) {
            rz_.set(g * H + j, c, v);
          } else {
            nx_.set(j, c, v);
          }
        }
        for (std::size_t c = 0; c < hs; ++c) {
          const float v = l.w_hh[src * hs + c];
          if (g < 2) {
            rz_.set(g * H + j, In + c, v);
          } else {
            nh_.set(j, c, v);
          }
        }
        if (g < 2) {
          bias(b_rz_, g * H + j, l.b_ih[src] + l.b_hh[src]);
        } else {
          b_nx_[j / kLanes][j % kLanes] = l.b_ih[src];
          b_nh_[j / kLanes][j % kLanes] = l.b_hh[src];
        }
      }
    }
  }

  VELEST_RT void reset() noexcept { h_.fill(0.0F); }

  /// h = GRU(x, h). x has In floats.
  VELEST_RT void step(const float* x) noexcept {
    v8f rz[2 * kHV];
    v8f n[kHV];
    v8f nh[kHV];
    matvec<2 * H, In, H>(rz_, x, h_.data(), b_rz_.data(), rz);
    for (auto& v : rz) {
      simd::sigmoid(v);
    }
    matvec<H, In, 0>(nx_, x, nullptr, b_nx_.data(), n);
    matvec<H, H, 0>(nh_, h_.data(), nullptr, b_nh_.data(), nh);
    for (std::size_t v = 0; v < kHV; ++v) {
      n[v] = n[v] + rz[v] * nh[v];
    }
    if (act_ == Activation::tanh) {
      for (auto& v : n) {
        simd::tanh(v);
      }
    } else {
      for (auto& v : n) {
        simd::leaky_relu(v, slope_);
      }
    }
    for (std::size_t v = 0; v < kHV; ++v) {
      v8f hv;
      __builtin_memcpy(&hv, &h_[v * kLanes], sizeof hv);
      const v8f z = rz[kHV + v];
      hv = (1.0F - z) * n[v] + z * hv;
      __builtin_memcpy(&h_[v * kLanes], &hv, sizeof hv);
    }
  }

  [[nodiscard]] const float* h() const noexcept { return h_.data(); }

 private:
  PackedMatrix<2 * H, In + H> rz_;  ///< rows r (0..H), z (H..2H); columns x then h
  PackedMatrix<H, In> nx_;
  PackedMatrix<H, H> nh_;
  std::array<v8f, 2 * kHV> b_rz_{};  ///< b_ih + b_hh of r and z
  std::array<v8f, kHV> b_nx_{};
  std::array<v8f, kHV> b_nh_{};
  alignas(32) std::array<float, H> h_{};
  Activation act_ = Activation::tanh;
  float slope_ = 0.0F;
};

/// GRU layers In -> H0 -> H1 ..., stepped in order.
template <std::size_t In, std::size_t... Hs>
struct LayerChain;

template <std::size_t In>
struct LayerChain<In> {
  static constexpr std::size_t kOut = In;
  void load(const ModelSpec& /*spec*/, std::size_t /*depth*/) noexcept {}
  VELEST_RT void reset() noexcept {}
  VELEST_RT const float* step(const float* x) noexcept { return x; }
  [[nodiscard]] const float* last_h() const noexcept { return nullptr; }
};

template <std::size_t In, std::size_t H, std::size_t... Rest>
struct LayerChain<In, H, Rest...> {
  static constexpr std::size_t kOut = LayerChain<H, Rest...>::kOut;
  GruLayer<In, H> layer;
  LayerChain<H, Rest...> rest;

  void load(const ModelSpec& spec, std::size_t depth) noexcept {
    layer.load(spec.layers[depth], spec.activation, spec.leaky_slope);
    rest.load(spec, depth + 1);
  }
  VELEST_RT void reset() noexcept {
    layer.reset();
    rest.reset();
  }
  VELEST_RT const float* step(const float* x) noexcept {
    layer.step(x);
    return rest.step(layer.h());
  }
  /// The last layer's hidden state.
  [[nodiscard]] const float* last_h() const noexcept {
    if constexpr (sizeof...(Rest) == 0) {
      return layer.h();
    } else {
      return rest.last_h();
    }
  }
};

std::string capacity_text(std::size_t max_in, std::size_t max_out, std::span<const std::size_t> hidden);

/// The checks every network does before taking a spec: layer count, sizes within capacity.
std::optional<LoadError> check_architecture(const ModelSpec& spec, std::size_t max_in, std::size_t max_out,
                                            std::span<const std::size_t> hidden, std::string_view origin);

}  // namespace detail

template <std::size_t MaxIn, std::size_t MaxOut, std::size_t... Hidden>
class GruNetwork {
 public:
  static_assert(sizeof...(Hidden) >= 1 && sizeof...(Hidden) <= kMaxLayers);
  static_assert(MaxIn >= 1 && MaxIn <= kSignalCount && MaxOut >= 1 && MaxOut <= kOutputCount);
  static constexpr std::size_t kMaxIn = MaxIn;
  static constexpr std::size_t kMaxOut = MaxOut;
  static constexpr std::array<std::size_t, sizeof...(Hidden)> kHidden{Hidden...};
  static constexpr std::size_t kInPad = detail::round_up(MaxIn, detail::kLanes);
  using Chain = detail::LayerChain<MaxIn, Hidden...>;
  static constexpr std::size_t kLastHidden = Chain::kOut;

  /// Takes a parsed weights file (start-up only). On error the network stays
  /// unloaded (loaded() == false) and the message says why.
  [[nodiscard]] std::optional<LoadError> load(const ModelSpec& spec, std::string_view origin) noexcept {
    loaded_ = false;
    if (auto e = detail::check_architecture(spec, MaxIn, MaxOut, kHidden, origin)) {
      return e;
    }
    n_in_ = spec.inputs.size();
    n_out_ = spec.outputs.size();
    std::copy(spec.inputs.begin(), spec.inputs.end(), inputs_.begin());
    std::copy(spec.outputs.begin(), spec.outputs.end(), outputs_.begin());
    for (std::size_t i = 0; i < kInPad; ++i) {
      const bool used = i < n_in_;
      mean_[i / detail::kLanes][i % detail::kLanes] = used ? spec.input_mean[i] : 0.0F;
      std_[i / detail::kLanes][i % detail::kLanes] = used ? spec.input_std[i] : 1.0F;
      used_[i / detail::kLanes][i % detail::kLanes] = used ? -1 : 0;
    }
    std::copy(spec.output_mean.begin(), spec.output_mean.end(), out_mean_.begin());
    std::copy(spec.output_std.begin(), spec.output_std.end(), out_std_.begin());
    chain_.load(spec, 0);
    dense_ = {};
    dense_b_ = {};
    const std::size_t hs = spec.layers.back().hidden_size;
    for (std::size_t o = 0; o < n_out_; ++o) {
      for (std::size_t c = 0; c < hs; ++c) {
        dense_[(o * kLastHidden + c) / detail::kLanes][c % detail::kLanes] = spec.dense_w[o * hs + c];
      }
      dense_b_[o] = spec.dense_b[o];
    }
    sample_rate_hz_ = spec.sample_rate_hz;
    variance_.load(spec);
    range_.load(spec);
    loaded_ = true;
    reset();
    return std::nullopt;
  }

  /// Zero hidden state (start of a drive).
  VELEST_RT void reset() noexcept { chain_.reset(); }

  /// One time step: raw (unnormalised) inputs in the weights file's order
  /// (the first inputs().size() used), outputs in its order (the first
  /// outputs().size() written). An input that is not finite (NaN, Inf) is
  /// refused: the state and `out` stay as they were and it returns false, so
  /// one bad sample cannot poison the hidden state for the rest of the drive.
  [[nodiscard]] VELEST_RT bool forward(const std::array<float, MaxIn>& raw, std::array<float, MaxOut>& out) noexcept {
    using detail::v8f;
    using detail::v8i;
    alignas(32) std::array<float, kInPad> x{};
    std::copy(raw.begin(), raw.end(), x.begin());
    v8f poison{};  // x * 0: 0 when finite, NaN for NaN or Inf
    for (std::size_t v = 0; v < kInPad / detail::kLanes; ++v) {
      v8f xv;
      __builtin_memcpy(&xv, &x[v * detail::kLanes], sizeof xv);
      xv = (xv - mean_[v]) / std_[v];
      xv = __builtin_bit_cast(v8f, __builtin_bit_cast(v8i, xv) & used_[v]);  // unused inputs: exactly 0
      poison += xv * 0.0F;
      __builtin_memcpy(&x[v * detail::kLanes], &xv, sizeof xv);
    }
    if (!loaded_ || !detail::all_zero(poison)) {
      return false;
    }
    const float* h = chain_.step(x.data());
    // Dense head as dot products: the last layer's state stays in registers.
    constexpr std::size_t kHV = kLastHidden / detail::kLanes;
    v8f hv[kHV];
    __builtin_memcpy(&hv[0], h, sizeof hv);
    for (std::size_t o = 0; o < MaxOut; ++o) {
      v8f acc = dense_[o * kHV] * hv[0];
      for (std::size_t v = 1; v < kHV; ++v) {
        acc += dense_[o * kHV + v] * hv[v];
      }
      const float y = detail::sum_lanes(acc) + dense_b_[o];
      if (o < n_out_) {
        out[o] = y * out_std_[o] + out_mean_[o];
      }
    }
    return true;
  }

  /// One time step from the app's signal frame; writes the model's outputs
  /// into `by_output` (indexed by Output) and leaves the others untouched.
  /// False (nothing written) when an input is not finite or nothing is loaded.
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

  /// Each output's predicted variance (file order) for the present hidden
  /// state, i.e. of the outputs of the last forward(); NaN without a head.
  VELEST_RT void variance(std::array<float, MaxOut>& var) const noexcept { variance_.evaluate(chain_.last_h(), var); }

  /// As variance(), into `by_output` (indexed by Output); the others untouched.
  VELEST_RT void variance_by_output(std::array<float, kOutputCount>& by_output) const noexcept {
    std::array<float, MaxOut> v{};
    variance(v);
    for (std::size_t o = 0; o < n_out_; ++o) {
      by_output[index(outputs_[o])] = v[o];
    }
  }

  /// The first of the frame's network inputs outside its training range
  /// widened by `margin` of the range at each end, or nullopt (all inside,
  /// or the file records no ranges).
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
  // (members ordered for the least padding)
  std::array<detail::v8f, kInPad / detail::kLanes> mean_{}, std_{};
  std::array<detail::v8i, kInPad / detail::kLanes> used_{};                 ///< all ones for the file's inputs
  std::array<detail::v8f, MaxOut * kLastHidden / detail::kLanes> dense_{};  ///< row-major [o][h]
  Chain chain_;
  std::size_t n_in_ = 0, n_out_ = 0;
  InputRange<MaxIn> range_;
  VarianceHead<MaxOut, kLastHidden> variance_;
  float sample_rate_hz_ = 0.0F;
  std::array<float, MaxOut> dense_b_{};
  std::array<float, MaxOut> out_mean_{}, out_std_{};
  bool loaded_ = false;
  std::array<Output, MaxOut> outputs_{};
  std::array<Signal, MaxIn> inputs_{};
};

/// The paper's networks over its 13 inputs and 5 outputs (capacity: any
/// feature subset of up to 13 signals, any output subset).
using Rnn1 = GruNetwork<13, 5, 64>;
using Rnn2 = GruNetwork<13, 5, 32, 32>;

}  // namespace velest::nn
