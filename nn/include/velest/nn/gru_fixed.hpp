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
/// Layout: like the float network, r and z fused, rows in blocks of the
/// kernel's size (kernel.hpp: 64 for avx2 and aarch64, 32 for sse2 and armhf),
/// but columns in PAIRS (fixed_packed_index): rows x 2 columns interleaved, so
/// one multiply-add-pairs instruction (pmaddwd: 4 rows in SSE2, 8 in AVX2) does
/// 8 or 16 multiply-accumulates into int32 lanes. The step is the selected
/// kernel's (kernel.hpp); integer arithmetic, so every kernel gives the same
/// bits (test_nn_gru_fixed checks it).

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string_view>
#include <utility>

#include "velest/nn/features.hpp"
#include "velest/nn/gru.hpp"
#include "velest/nn/kernel.hpp"
#include "velest/nn/model_io.hpp"
#include "velest/nn/uncertainty.hpp"
#include "velest/nn/weights.hpp"
#include "velest/platform/realtime.hpp"

namespace velest::nn {

namespace fixed {

inline constexpr int kPreFrac = detail::kFixedPreFrac;        ///< Q3.12 pre-activations (the tables' input)
inline constexpr int kTanhActFrac = 12;                       ///< Q3.12 x and h for tanh models (|h| < 1)
inline constexpr int kLeakyActFrac = 10;                      ///< Q5.10 x and h for leaky-ReLU models (h unbounded)
inline constexpr int kGateFrac = detail::kFixedGateFrac;      ///< Q0.15 gates
inline constexpr int kTableSegments = 512;                    ///< over [-8, 8): 1/32 wide
inline constexpr int kTableShift = detail::kFixedTableShift;  ///< Q12 input + 32768 -> segment index
using Table = std::array<std::int32_t, kTableSegments>;       ///< (value << 16) | (slope & 0xFFFF), Q15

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

std::int16_t quantize(float v, int frac) noexcept;

/// One fixed-point GRU layer, input capacity In (padded to even), hidden H.
template <std::size_t In, std::size_t H>
class GruLayer {
 public:
  static_assert(H % 8 == 0);
  static constexpr std::size_t kIn = In + In % 2;
  static constexpr std::size_t kHidden = H;

  /// Quantises a layer for kernel `k`; false when its weights are too large for the formats.
  bool load(const GruLayerWeights& l, Activation act, float slope, const detail::KernelTable& k) noexcept {
    *this = GruLayer{};
    kernel_ = &k;
    block_rz_ = detail::kernel_block_rows(2 * H, k.max_block_rows);
    block_n_ = detail::kernel_block_rows(H, k.max_block_rows);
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
    frac_rz_ = *frz;
    frac_nx_ = *fnx;
    frac_nh_ = *fnh;
    constexpr float kAct = 1 << kPreFrac;  // biases are added to Q12 pre-activations
    for (std::size_t g = 0; g < 3; ++g) {
      for (std::size_t j = 0; j < hs; ++j) {
        const std::size_t src = g * hs + j;
        for (std::size_t c = 0; c < is; ++c) {
          const float v = l.w_ih[src * is + c];
          if (g < 2) {
            rz_[detail::fixed_packed_index(g * H + j, c, kIn + H, block_rz_)] = quantize(v, frac_rz_);
          } else {
            nx_[detail::fixed_packed_index(j, c, kIn, block_n_)] = quantize(v, frac_nx_);
          }
        }
        for (std::size_t c = 0; c < hs; ++c) {
          const float v = l.w_hh[src * hs + c];
          if (g < 2) {
            rz_[detail::fixed_packed_index(g * H + j, kIn + c, kIn + H, block_rz_)] = quantize(v, frac_rz_);
          } else {
            nh_[detail::fixed_packed_index(j, c, H, block_n_)] = quantize(v, frac_nh_);
          }
        }
        const auto q = [&](float v) { return static_cast<std::int32_t>(std::lround(v * kAct)); };
        if (g < 2) {
          b_rz_[g * H + j] = q(l.b_ih[src] + l.b_hh[src]);
        } else {
          b_nx_[j] = q(l.b_ih[src]);
          b_nh_[j] = q(l.b_hh[src]);
        }
      }
    }
    tables_ = &tables();
    return true;
  }

  VELEST_RT void reset() noexcept {
    h_.fill(0);
    h2_.fill(0);
  }
  /// Exchanges the hidden state with the second one the layer keeps (see the network's swap_state()).
  VELEST_RT void swap_state() noexcept { std::swap(h_, h2_); }

  /// h = GRU(x, h); x: kIn Q12 activations.
  VELEST_RT void step(const std::int16_t* x) noexcept {
    const int a = act_frac_;
    const detail::FixedLayerView view{rz_.data(),
                                      nx_.data(),
                                      nh_.data(),
                                      b_rz_.data(),
                                      b_nx_.data(),
                                      b_nh_.data(),
                                      tables_->sigmoid.data(),
                                      tables_->tanh.data(),
                                      frac_rz_ + a - kPreFrac,
                                      frac_nx_ + a - kPreFrac,
                                      frac_nh_ + a - kPreFrac,
                                      kIn,
                                      H,
                                      block_rz_,
                                      block_n_,
                                      act_ == Activation::tanh,
                                      a,
                                      slope_q15_};
    kernel_->fixed_gru_step(view, x, h_.data());
  }

  [[nodiscard]] const std::int16_t* h() const noexcept { return h_.data(); }
  [[nodiscard]] int act_frac() const noexcept { return act_frac_; }

 private:
  alignas(32) std::array<std::int16_t, 2 * H*(kIn + H)> rz_{};  ///< kernel.hpp's fixed_packed_index
  alignas(32) std::array<std::int16_t, H * kIn> nx_{};
  alignas(32) std::array<std::int16_t, H * H> nh_{};
  alignas(32) std::array<std::int32_t, 2 * H> b_rz_{};  ///< Q12
  alignas(32) std::array<std::int32_t, H> b_nx_{};
  alignas(32) std::array<std::int32_t, H> b_nh_{};
  alignas(32) std::array<std::int16_t, H> h_{};
  alignas(32) std::array<std::int16_t, H> h2_{};  ///< the second hidden state (swap_state())
  const Tables* tables_ = nullptr;
  const detail::KernelTable* kernel_ = &detail::kReferenceKernel;
  std::size_t block_rz_ = 8;
  std::size_t block_n_ = 8;
  int frac_rz_ = 0;
  int frac_nx_ = 0;
  int frac_nh_ = 0;
  Activation act_ = Activation::tanh;
  int act_frac_ = kTanhActFrac;
  std::int32_t slope_q15_ = 0;
};

template <std::size_t In, std::size_t... Hs>
struct LayerChain;

template <std::size_t In>
struct LayerChain<In> {
  static constexpr std::size_t kOut = In;
  bool load(const ModelSpec& /*spec*/, std::size_t /*depth*/, const detail::KernelTable& /*k*/) noexcept {
    return true;
  }
  VELEST_RT void reset() noexcept {}
  VELEST_RT void swap_state() noexcept {}
  VELEST_RT const std::int16_t* step(const std::int16_t* x) noexcept { return x; }
  [[nodiscard]] const std::int16_t* last_h() const noexcept { return nullptr; }
};

template <std::size_t In, std::size_t H, std::size_t... Rest>
struct LayerChain<In, H, Rest...> {
  static constexpr std::size_t kOut = LayerChain<H, Rest...>::kOut;
  GruLayer<In, H> layer;
  LayerChain<H, Rest...> rest;
  bool load(const ModelSpec& spec, std::size_t depth, const detail::KernelTable& k) noexcept {
    return layer.load(spec.layers[depth], spec.activation, spec.leaky_slope, k) && rest.load(spec, depth + 1, k);
  }
  VELEST_RT void reset() noexcept {
    layer.reset();
    rest.reset();
  }
  VELEST_RT void swap_state() noexcept {
    layer.swap_state();
    rest.swap_state();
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
class FixedGruNetwork  // NOLINT(clang-analyzer-optin.performance.Padding): 32 B of 60 kB at 19 inputs
    : public detail::NetworkFront<FixedGruNetwork<MaxIn, MaxOut, Hidden...>, MaxIn, MaxOut> {
  using Front = detail::NetworkFront<FixedGruNetwork, MaxIn, MaxOut>;
  using Front::io_;
  using Front::loaded_;

 public:
  static_assert(sizeof...(Hidden) >= 1 && sizeof...(Hidden) <= kMaxLayers);
  static_assert(MaxIn >= 1 && MaxIn <= kSignalCount && MaxOut >= 1 && MaxOut <= kOutputCount);
  static constexpr std::size_t kMaxIn = MaxIn;
  static constexpr std::size_t kMaxOut = MaxOut;
  static constexpr std::array<std::size_t, sizeof...(Hidden)> kHidden{Hidden...};
  static constexpr std::size_t kInPad = detail::round_up(MaxIn, 2);
  using Chain = fixed::LayerChain<MaxIn, Hidden...>;
  static constexpr std::size_t kLastHidden = Chain::kOut;
  static constexpr std::size_t kDenseCols = detail::round_up(kLastHidden, 16);  ///< the dense rows, zero-padded

  [[nodiscard]] std::optional<LoadError> load(const ModelSpec& spec, std::string_view origin) noexcept {
    loaded_ = false;
    if (auto e = detail::check_architecture(spec, MaxIn, MaxOut, kHidden, origin)) {
      return e;
    }
    kernel_ = &detail::selected_table();
    if (!chain_.load(spec, 0, *kernel_)) {
      return LoadError{LoadErrorCode::bad_value,
                       std::string{origin} +
                           ": weights too large for the fixed-point formats (a row's "
                           "sum |w| must stay below 2^15 / 2^(13 - activation fraction bits))"};
    }
    io_.load(spec);
    const std::size_t hs = spec.layers.back().hidden_size;
    float max_abs = 0.0F;
    float max_l1 = 0.0F;
    for (std::size_t o = 0; o < io_.n_out(); ++o) {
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
    for (std::size_t o = 0; o < io_.n_out(); ++o) {
      for (std::size_t c = 0; c < hs; ++c) {
        dense_[o * kDenseCols + c] = fixed::quantize(spec.dense_w[o * hs + c], *f);
      }
      dense_b_[o] = spec.dense_b[o];
    }
    variance_.load(spec);
    loaded_ = true;
    reset();
    return std::nullopt;
  }

  /// As GruNetwork::reset() and GruNetwork::swap_state(): the hidden state, and the second one.
  VELEST_RT void reset() noexcept { chain_.reset(); }
  VELEST_RT void swap_state() noexcept { chain_.swap_state(); }

  /// As GruNetwork::forward: false (state kept) for a non-finite input.
  [[nodiscard]] VELEST_RT bool forward(const std::array<float, MaxIn>& raw, std::array<float, MaxOut>& out) noexcept {
    if (!loaded_) {
      return false;
    }
    alignas(32) std::array<std::int16_t, kInPad> x{};
    for (std::size_t i = 0; i < io_.n_in(); ++i) {
      const float xn = io_.normalised(raw, i);
      if (!std::isfinite(xn)) {
        return false;
      }
      const float q = std::clamp(xn * static_cast<float>(1 << act_frac_), -32767.0F, 32767.0F);
      x[i] = static_cast<std::int16_t>(std::lrint(q));
    }
    const std::int16_t* h = chain_.step(x.data());
    alignas(32) std::array<std::int16_t, kDenseCols> hv{};
    std::copy(h, h + kLastHidden, hv.begin());
    alignas(32) std::array<std::int32_t, MaxOut> acc{};
    kernel_->fixed_dense(dense_.data(), MaxOut, kDenseCols, hv.data(), acc.data());
    for (std::size_t o = 0; o < io_.n_out(); ++o) {
      out[o] = io_.denormalised(static_cast<float>(acc[o]) * dense_scale_ + dense_b_[o], o);
    }
    return true;
  }

  /// As GruNetwork::variance: the variance head on the dequantised hidden state.
  VELEST_RT void variance(std::array<float, MaxOut>& var) const noexcept {
    variance_.evaluate(chain_.last_h(), act_frac_, var);
  }

  [[nodiscard]] bool has_variance() const noexcept { return variance_.present(); }
  /// The kernel the last load() took (kernel.hpp's selected_kernel() then).
  [[nodiscard]] Kernel kernel() const noexcept { return kernel_->id; }

 private:
  Chain chain_;
  VarianceHead<MaxOut, kLastHidden> variance_;
  alignas(32) std::array<std::int16_t, MaxOut * kDenseCols> dense_{};  ///< row-major [o][h], zero-padded to 16
  const detail::KernelTable* kernel_ = &detail::kReferenceKernel;
  float dense_scale_ = 0.0F;
  int act_frac_ = fixed::kTanhActFrac;
  std::array<float, MaxOut> dense_b_{};
};

using FixedRnn1 = FixedGruNetwork<13, 5, 64>;
using FixedRnn2 = FixedGruNetwork<13, 5, 32, 32>;

}  // namespace velest::nn
