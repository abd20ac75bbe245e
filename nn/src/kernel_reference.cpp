// The reference kernel: the GRU equations as plain loops over the packed
// matrices, with libm's exp and tanh. No vectors, no shared code with the
// vector kernels: the yardstick the tests hold them to.
#include <cmath>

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
  float rz[2 * kKernelMaxHidden];
  float n[kKernelMaxHidden];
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

}  // namespace

const KernelTable kReferenceKernel{Kernel::reference, 32, &reference_gru_step, &reference_dense};

}  // namespace velest::nn::detail
