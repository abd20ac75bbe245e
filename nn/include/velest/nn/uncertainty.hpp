#pragma once
/// @file
/// What a network knows about its own reliability, beside its GRU layers and
/// dense layer (which stay as they are): the variance head of a version 2
/// weights file (weights.hpp) and the range of each input in its training data.
///
/// - VarianceHead<MaxOut, H>: a second dense layer over the last GRU layer's
///   hidden state; output o's variance = exp(clamp(W_var h + b_var, -30, 30))_o
///   * output_std_o^2 * scale_o. 5 x 64 multiply-adds and 5 exponentials per
///   step for RNN-1. The fixed-point networks give it their hidden state
///   dequantised (the head runs in float in both precisions).
/// - InputRange<MaxIn>: inside() tells whether every input is within its
///   training range widened by a margin (a share of the range at each end).
///
/// Both are loaded at start-up and allocation-free, noexcept afterwards.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>

#include "velest/nn/weights.hpp"
#include "velest/platform/realtime.hpp"

namespace velest::nn {

inline constexpr float kMaxLogVariance = 30.0F;  ///< |log-variance| is clamped to this (as model.py's forward_dist)

template <std::size_t MaxOut, std::size_t H>
class VarianceHead {
 public:
  /// Copies the spec's head (zero-padded to H); without one, present() is false.
  void load(const ModelSpec& spec) noexcept {
    *this = VarianceHead{};
    if (!spec.has_variance || spec.layers.empty()) {
      return;
    }
    const std::size_t hs = spec.layers.back().hidden_size;
    n_out_ = std::min(spec.outputs.size(), MaxOut);
    for (std::size_t o = 0; o < n_out_; ++o) {
      for (std::size_t c = 0; c < hs && c < H; ++c) {
        w_[c][o / 4][o % 4] = spec.var_w[o * hs + c];
      }
      b_[o] = spec.var_b[o];
      k_[o] = spec.output_std[o] * spec.output_std[o] * spec.var_scale[o];
    }
    present_ = true;
  }

  [[nodiscard]] bool present() const noexcept { return present_; }

  /// Each output's variance (its units squared), in the file's output order,
  /// from the last layer's hidden state `h` (H floats). Without a head: NaN.
  VELEST_RT void evaluate(const float* h, std::array<float, MaxOut>& var) const noexcept {
    // Every output's sum in a lane of its own (4-float vectors), the hidden state taken in order: for each
    // output the same float operations in the same order as one output after another, so the same bits.
    std::array<F4, kVectors> s{};
    std::memcpy(s.data(), b_.data(), sizeof b_);
    for (std::size_t c = 0; c < H; ++c) {
      const F4 hc = F4{} + h[c];
      for (std::size_t v = 0; v < kVectors; ++v) {
        s[v] += w_[c][v] * hc;
      }
    }
    std::array<float, kLanes> sum{};
    std::memcpy(sum.data(), s.data(), sizeof sum);
    for (std::size_t o = 0; o < MaxOut; ++o) {
      if (!present_ || o >= n_out_) {
        var[o] = std::numeric_limits<float>::quiet_NaN();
        continue;
      }
      var[o] = std::exp(std::clamp(sum[o], -kMaxLogVariance, kMaxLogVariance)) * k_[o];
    }
  }

  /// The same from a fixed-point hidden state with `frac` fraction bits.
  VELEST_RT void evaluate(const std::int16_t* h, int frac, std::array<float, MaxOut>& var) const noexcept {
    std::array<float, H> hf{};
    const float lsb = std::ldexp(1.0F, -frac);
    for (std::size_t c = 0; c < H; ++c) {
      hf[c] = static_cast<float>(h[c]) * lsb;
    }
    evaluate(hf.data(), var);
  }

 private:
  using F4 = float __attribute__((vector_size(16)));  // 4 floats: SSE2 and NEON registers, lane by lane elsewhere
  static constexpr std::size_t kVectors = (MaxOut + 3) / 4;
  static constexpr std::size_t kLanes = 4 * kVectors;
  std::array<std::array<F4, kVectors>, H> w_{};  // transposed: output o's weight of h[c] in w_[c][o / 4][o % 4]
  std::array<float, kLanes> b_{};                // zeros past the outputs, as the weights
  std::array<float, MaxOut> k_{};                ///< output_std^2 * scale
  std::size_t n_out_ = 0;
  bool present_ = false;
};

template <std::size_t MaxIn>
class InputRange {
 public:
  void load(const ModelSpec& spec) noexcept {
    *this = InputRange{};
    n_ = std::min(spec.inputs.size(), MaxIn);
    for (std::size_t i = 0; i < n_ && i < spec.input_min.size() && i < spec.input_max.size(); ++i) {
      // A range as wide as the float type (version 1 files, or an input
      // without one) is no range: that input is never outside.
      const double width = static_cast<double>(spec.input_max[i]) - static_cast<double>(spec.input_min[i]);
      known_[i] = width < static_cast<double>(std::numeric_limits<float>::max());
      lo_[i] = spec.input_min[i];
      hi_[i] = spec.input_max[i];
    }
  }

  /// True when the file records a range for at least one input (version 2).
  [[nodiscard]] bool known() const noexcept {
    return std::any_of(known_.begin(), known_.begin() + static_cast<std::ptrdiff_t>(n_), [](bool k) { return k; });
  }

  /// The index of the first input (file order) outside [min - m, max + m],
  /// m = margin * (max - min), or -1 when all are inside (NaN counts as outside).
  [[nodiscard]] VELEST_RT int first_outside(const std::array<float, MaxIn>& raw, float margin) const noexcept {
    for (std::size_t i = 0; i < n_; ++i) {
      if (!known_[i]) {
        continue;
      }
      const float m = margin * (hi_[i] - lo_[i]);
      if (!(raw[i] >= lo_[i] - m && raw[i] <= hi_[i] + m)) {
        return static_cast<int>(i);
      }
    }
    return -1;
  }

 private:
  std::array<float, MaxIn> lo_{}, hi_{};
  std::array<bool, MaxIn> known_{};
  std::size_t n_ = 0;
};

}  // namespace velest::nn
