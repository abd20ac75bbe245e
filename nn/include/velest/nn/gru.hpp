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
/// blocks sized for the kernel's registers (kernel.hpp: 64 rows for avx2 and
/// aarch64 neon, 32 for sse2 and armhf) with the columns of a block contiguous,
/// so the inner loop is one broadcast and one multiply-add per accumulator
/// register per column, reading the weights once, in order. The kernel is the
/// one selected when load() runs (kernel.hpp; kernel() says which).

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>

#include "velest/nn/features.hpp"
#include "velest/nn/kernel.hpp"
#include "velest/nn/model_io.hpp"
#include "velest/nn/uncertainty.hpp"
#include "velest/nn/weights.hpp"
#include "velest/platform/realtime.hpp"

namespace velest::nn {

namespace detail {

/// Hidden sizes are multiples of 8 (the packing's smallest block).
inline constexpr std::size_t kLanes = 8;

[[nodiscard]] constexpr std::size_t round_up(std::size_t n, std::size_t m) noexcept { return (n + m - 1) / m * m; }

/// One GRU layer with input capacity In and hidden capacity H (H % 8 == 0):
/// its packed weights (kernel.hpp's layout, in the block size of the kernel
/// it was loaded for) and hidden state; the kernel does the step.
template <std::size_t In, std::size_t H>
class GruLayer {
 public:
  static_assert(H % kLanes == 0, "hidden size must be a multiple of 8");
  static_assert(H <= kKernelMaxHidden, "hidden size above the kernels' capacity");
  static constexpr std::size_t kIn = In;
  static constexpr std::size_t kHidden = H;

  /// Copies (zero-padded) weights in for kernel `k`; the spec's sizes must fit (checked by the caller).
  void load(const GruLayerWeights& l, Activation act, float slope, const KernelTable& k) noexcept {
    *this = GruLayer{};
    kernel_ = &k;
    block_rz_ = kernel_block_rows(2 * H, k.max_block_rows);
    block_n_ = kernel_block_rows(H, k.max_block_rows);
    tanh_ = act == Activation::tanh;
    slope_ = slope;
    const std::size_t hs = l.hidden_size;
    const std::size_t is = l.input_size;
    for (std::size_t g = 0; g < 3; ++g) {
      for (std::size_t j = 0; j < hs; ++j) {
        const std::size_t src = g * hs + j;  // PyTorch row: gate g, unit j
        for (std::size_t c = 0; c < is; ++c) {
          const float v = l.w_ih[src * is + c];
          if (g < 2) {
            rz_[packed_index(g * H + j, c, In + H, block_rz_)] = v;
          } else {
            nx_[packed_index(j, c, In, block_n_)] = v;
          }
        }
        for (std::size_t c = 0; c < hs; ++c) {
          const float v = l.w_hh[src * hs + c];
          if (g < 2) {
            rz_[packed_index(g * H + j, In + c, In + H, block_rz_)] = v;
          } else {
            nh_[packed_index(j, c, H, block_n_)] = v;
          }
        }
        if (g < 2) {
          b_rz_[g * H + j] = l.b_ih[src] + l.b_hh[src];
        } else {
          b_nx_[j] = l.b_ih[src];
          b_nh_[j] = l.b_hh[src];
        }
      }
    }
  }

  VELEST_RT void reset() noexcept {
    h_.fill(0.0F);
    h2_.fill(0.0F);
  }
  /// Exchanges the hidden state with the second one the layer keeps (see the network's swap_state()).
  VELEST_RT void swap_state() noexcept { std::swap(h_, h2_); }

  /// h = GRU(x, h). x has In floats.
  VELEST_RT void step(const float* x) noexcept {
    const FloatLayerView view{rz_.data(), nx_.data(), nh_.data(), b_rz_.data(), b_nx_.data(), b_nh_.data(),
                              In,         H,          block_rz_,  block_n_,     tanh_,        slope_};
    kernel_->gru_step(view, x, h_.data());
  }

  [[nodiscard]] const float* h() const noexcept { return h_.data(); }

 private:
  alignas(32) std::array<float, 2 * H*(In + H)> rz_{};  ///< rows r (0..H), z (H..2H); columns x then h
  alignas(32) std::array<float, H * In> nx_{};
  alignas(32) std::array<float, H * H> nh_{};
  alignas(32) std::array<float, 2 * H> b_rz_{};  ///< b_ih + b_hh of r and z
  alignas(32) std::array<float, H> b_nx_{};
  alignas(32) std::array<float, H> b_nh_{};
  alignas(32) std::array<float, H> h_{};
  alignas(32) std::array<float, H> h2_{};  ///< the second hidden state (swap_state())
  const KernelTable* kernel_ = &kReferenceKernel;
  std::size_t block_rz_ = 8;
  std::size_t block_n_ = 8;
  float slope_ = 0.0F;
  bool tanh_ = true;
};

/// GRU layers In -> H0 -> H1 ..., stepped in order.
template <std::size_t In, std::size_t... Hs>
struct LayerChain;

template <std::size_t In>
struct LayerChain<In> {
  static constexpr std::size_t kOut = In;
  void load(const ModelSpec& /*spec*/, std::size_t /*depth*/, const KernelTable& /*k*/) noexcept {}
  VELEST_RT void reset() noexcept {}
  VELEST_RT void swap_state() noexcept {}
  VELEST_RT const float* step(const float* x) noexcept { return x; }
  [[nodiscard]] const float* last_h() const noexcept { return nullptr; }
};

template <std::size_t In, std::size_t H, std::size_t... Rest>
struct LayerChain<In, H, Rest...> {
  static constexpr std::size_t kOut = LayerChain<H, Rest...>::kOut;
  GruLayer<In, H> layer;
  LayerChain<H, Rest...> rest;

  void load(const ModelSpec& spec, std::size_t depth, const KernelTable& k) noexcept {
    layer.load(spec.layers[depth], spec.activation, spec.leaky_slope, k);
    rest.load(spec, depth + 1, k);
  }
  VELEST_RT void reset() noexcept {
    layer.reset();
    rest.reset();
  }
  VELEST_RT void swap_state() noexcept {
    layer.swap_state();
    rest.swap_state();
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
class GruNetwork : public detail::NetworkFront<GruNetwork<MaxIn, MaxOut, Hidden...>, MaxIn, MaxOut> {
  using Front = detail::NetworkFront<GruNetwork, MaxIn, MaxOut>;
  using Front::io_;
  using Front::loaded_;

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
    io_.load(spec);
    kernel_ = &detail::selected_table();
    chain_.load(spec, 0, *kernel_);
    dense_ = {};
    dense_b_ = {};
    const std::size_t hs = spec.layers.back().hidden_size;
    for (std::size_t o = 0; o < io_.n_out(); ++o) {
      for (std::size_t c = 0; c < hs; ++c) {
        dense_[o * kLastHidden + c] = spec.dense_w[o * hs + c];
      }
      dense_b_[o] = spec.dense_b[o];
    }
    variance_.load(spec);
    loaded_ = true;
    reset();
    return std::nullopt;
  }

  /// Zero hidden state (start of a drive); the second one too.
  VELEST_RT void reset() noexcept { chain_.reset(); }

  /// Exchanges the hidden state with a second one the network keeps (zero after load() and reset()): a
  /// second sequence, e.g. the drive's mirror image (app::EstimatorConfig::gru_mirror_average), runs on
  /// the same weights between two calls. Bounded: one copy of each layer's state.
  VELEST_RT void swap_state() noexcept { chain_.swap_state(); }

  /// One time step: raw (unnormalised) inputs in the weights file's order
  /// (the first inputs().size() used), outputs in its order (the first
  /// outputs().size() written). An input that is not finite (NaN, Inf) is
  /// refused: the state and `out` stay as they were and it returns false, so
  /// one bad sample cannot poison the hidden state for the rest of the drive.
  [[nodiscard]] VELEST_RT bool forward(const std::array<float, MaxIn>& raw, std::array<float, MaxOut>& out) noexcept {
    alignas(32) std::array<float, kInPad> x{};  // inputs past io_.n_in(): exactly 0
    bool finite = true;
    for (std::size_t i = 0; i < io_.n_in(); ++i) {
      x[i] = io_.normalised(raw, i);
      finite = finite && std::isfinite(x[i]);
    }
    if (!loaded_ || !finite) {
      return false;
    }
    const float* h = chain_.step(x.data());
    alignas(32) std::array<float, MaxOut> y{};
    kernel_->dense(dense_.data(), MaxOut, kLastHidden, h, y.data());
    for (std::size_t o = 0; o < io_.n_out(); ++o) {
      out[o] = io_.denormalised(y[o] + dense_b_[o], o);
    }
    return true;
  }

  /// Each output's predicted variance (file order) for the present hidden
  /// state, i.e. of the outputs of the last forward(); NaN without a head.
  VELEST_RT void variance(std::array<float, MaxOut>& var) const noexcept { variance_.evaluate(chain_.last_h(), var); }

  [[nodiscard]] bool has_variance() const noexcept { return variance_.present(); }
  /// The kernel the last load() took (kernel.hpp's selected_kernel() then).
  [[nodiscard]] Kernel kernel() const noexcept { return kernel_->id; }

 private:
  // (members ordered for the least padding)
  alignas(32) std::array<float, MaxOut * kLastHidden> dense_{};  ///< row-major [o][h]
  Chain chain_;
  const detail::KernelTable* kernel_ = &detail::kReferenceKernel;
  VarianceHead<MaxOut, kLastHidden> variance_;
  std::array<float, MaxOut> dense_b_{};
};

/// The paper's networks over its 13 inputs and 5 outputs (capacity: any
/// feature subset of up to 13 signals, any output subset).
using Rnn1 = GruNetwork<13, 5, 64>;
using Rnn2 = GruNetwork<13, 5, 32, 32>;

}  // namespace velest::nn
