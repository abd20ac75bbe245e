// The reference kernel: the GRU equations as plain loops over the packed
// matrices, with libm's exp and tanh. No vectors, no shared code with the
// vector kernels: the yardstick the tests hold them to.
#include <cmath>
#include <cstdint>

#include "velest/nn/kernel.hpp"

namespace velest::nn::detail {
namespace {

/// Row `row` of a packed [rows x cols] matrix times [a; b] plus bias.
float row_dot(const float* w, std::size_t row, std::size_t cols, std::size_t block, const float* a, std::size_t ca,
              const float* b, float bias) noexcept {
  float s = bias;
  for (std::size_t c = 0; c < cols; ++c) {
    s += w[packed_index(row, c, cols, block)] * (c < ca ? a[c] : b[c - ca]);
  }
  return s;
}

void reference_gru_step(const FloatLayerView& l, const float* x, float* h) noexcept {
  const std::size_t hs = l.hidden;
  float rz[2 * kKernelMaxHidden] = {};
  float n[kKernelMaxHidden] = {};
  for (std::size_t j = 0; j < 2 * hs; ++j) {
    const float g = row_dot(l.w_rz, j, l.in + hs, l.block_rz, x, l.in, h, l.b_rz[j]);
    rz[j] = 1.0F / (1.0F + std::exp(-g));
  }
  for (std::size_t j = 0; j < hs; ++j) {
    const float gx = row_dot(l.w_nx, j, l.in, l.block_n, x, l.in, nullptr, l.b_nx[j]);
    const float gh = row_dot(l.w_nh, j, hs, l.block_n, h, hs, nullptr, l.b_nh[j]);
    const float pre = gx + rz[j] * gh;
    n[j] = l.tanh ? std::tanh(pre) : (pre >= 0.0F ? pre : l.slope * pre);
  }
  for (std::size_t j = 0; j < hs; ++j) {
    const float z = rz[hs + j];
    h[j] = (1.0F - z) * n[j] + z * h[j];
  }
}

void reference_dense(const float* w, std::size_t rows, std::size_t cols, const float* h, float* y) noexcept {
  for (std::size_t o = 0; o < rows; ++o) {
    float s = 0.0F;
    for (std::size_t c = 0; c < cols; ++c) {
      s += w[o * cols + c] * h[c];
    }
    y[o] = s;
  }
}

// Fixed point: the same integer arithmetic as the vector kernels, one value at a time.

std::int32_t clamp32(std::int64_t v, std::int32_t lo, std::int32_t hi) noexcept {
  return static_cast<std::int32_t>(v < lo ? lo : (v > hi ? hi : v));
}

/// Row `row` of a packed int16 matrix times [a; b] (int32 accumulation), rounded, shifted, plus bias.
std::int32_t fixed_row(const std::int16_t* w, std::size_t row, std::size_t cols, std::size_t block,
                       const std::int16_t* a, std::size_t ca, const std::int16_t* b, int shift,
                       std::int32_t bias) noexcept {
  std::int32_t acc = std::int32_t{1} << (shift - 1);
  for (std::size_t c = 0; c < cols; ++c) {
    acc += std::int32_t{w[fixed_packed_index(row, c, cols, block)]} * (c < ca ? a[c] : b[c - ca]);
  }
  return (acc >> shift) + bias;
}

}  // namespace

std::int32_t fixed_lookup(const std::int32_t* table, std::int32_t v) noexcept {
  const std::int32_t u = clamp32(v, -32768, 32767) + 32768;
  const std::int32_t e = table[u >> kFixedTableShift];
  const std::int32_t frac = u & ((1 << kFixedTableShift) - 1);
  const std::int32_t value = e >> 16;
  const auto slope = static_cast<std::int16_t>(e & 0xFFFF);
  return value + ((slope * frac + (1 << (kFixedTableShift - 1))) >> kFixedTableShift);
}

namespace {

void reference_fixed_gru_step(const FixedLayerView& l, const std::int16_t* x, std::int16_t* h) noexcept {
  const std::size_t hs = l.hidden;
  std::int32_t rz[2 * kKernelMaxHidden] = {};
  std::int32_t n[kKernelMaxHidden] = {};
  constexpr std::int32_t kHalfGate = 1 << (kFixedGateFrac - 1);
  for (std::size_t j = 0; j < 2 * hs; ++j) {
    rz[j] = fixed_lookup(l.sigmoid, fixed_row(l.w_rz, j, l.in + hs, l.block_rz, x, l.in, h, l.shift_rz, l.b_rz[j]));
  }
  for (std::size_t j = 0; j < hs; ++j) {
    const std::int32_t nx = fixed_row(l.w_nx, j, l.in, l.block_n, x, l.in, nullptr, l.shift_nx, l.b_nx[j]);
    const std::int32_t nh = fixed_row(l.w_nh, j, hs, l.block_n, h, hs, nullptr, l.shift_nh, l.b_nh[j]);
    std::int32_t v = nx + ((rz[j] * clamp32(nh, -65535, 65535) + kHalfGate) >> kFixedGateFrac);  // Q12
    if (l.tanh) {
      const int sh = kFixedGateFrac - l.act_frac;
      v = (fixed_lookup(l.tanh_table, v) + (1 << (sh - 1))) >> sh;
    } else {
      const int sh = kFixedPreFrac - l.act_frac;
      v = clamp32(v, -65535, 65535);
      v = v >= 0 ? v : (v * l.slope_q15 + kHalfGate) >> kFixedGateFrac;
      v = (v + (1 << (sh - 1))) >> sh;
    }
    n[j] = clamp32(v, -32767, 32767);
  }
  for (std::size_t j = 0; j < hs; ++j) {
    const std::int32_t z = rz[hs + j];
    const std::int32_t hv = n[j] + ((z * (h[j] - n[j]) + kHalfGate) >> kFixedGateFrac);
    h[j] = static_cast<std::int16_t>(clamp32(hv, -32767, 32767));
  }
}

void reference_fixed_dense(const std::int16_t* w, std::size_t rows, std::size_t cols, const std::int16_t* h,
                           std::int32_t* y) noexcept {
  for (std::size_t o = 0; o < rows; ++o) {
    std::int32_t s = 0;
    for (std::size_t c = 0; c < cols; ++c) {
      s += std::int32_t{w[o * cols + c]} * h[c];
    }
    y[o] = s;
  }
}

}  // namespace

const KernelTable kReferenceKernel{
    Kernel::reference, 32, &reference_gru_step, &reference_dense, &reference_fixed_gru_step, &reference_fixed_dense};

}  // namespace velest::nn::detail
