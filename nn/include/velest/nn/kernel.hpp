#pragma once
/// @file
/// The networks' inner loops (float and fixed-point GRU layer step, dense
/// head), one implementation per instruction set, chosen once at start-up:
///
///   reference  plain C++ loops, libm's exp/tanh: the tests' yardstick
///   sse2       4-lane xmm vectors (every x86-64 CPU)
///   avx2       8-lane ymm vectors with FMA (x86-64-v3: Haswell, Zen and later)
///   neon       4-lane q registers (aarch64; armhf with -mfpu=neon-vfpv4), FMA
///   avx512     16-lane zmm vectors with FMA (AVX512F/BW/VL: Skylake-X, Zen 4)
///
/// x86-64 binaries hold all four x86 kernels (avx2 and avx512 each compiled
/// with their flags in a file of their own) and pick at start-up: `auto` is the
/// best one the CPU runs (CPUID), avx512 excepted: the diagnostics ident has no
/// value for it (best_kernel()), so it runs only where selected, and the app
/// refuses it (app_config.cpp) until the DBC can report it. A network takes the selected kernel when it loads
/// (load() reads it; the cyclic path only calls through the pointer it stored).
///
/// FMA policy (measured in nn/README.md): the vector kernels fuse multiply and
/// add where the hardware has it (avx2, neon); VELEST_NN_FMA=OFF at configure
/// time turns it off. Kernels differ in rounding, never by more than the golden
/// tolerance (1e-5 absolute on normalised outputs, PyTorch's double-checked
/// float results); results are bit-identical run to run for one kernel, not
/// across kernels. The MKF (estimation/) never contracts (-ffp-contract=off).

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>

namespace velest::nn {

/// The values are the diagnostics ident's (drivers/velest.dbc VAL_ 1042 nn_kernel): new kernels come last.
enum class Kernel : std::uint8_t { reference, sse2, avx2, neon, avx512 };

/// "reference", "sse2", "avx2", "neon", "avx512".
[[nodiscard]] std::string_view kernel_name(Kernel k) noexcept;

/// The kernels this binary holds and this CPU runs, reference first, fastest last.
[[nodiscard]] std::span<const Kernel> available_kernels() noexcept;

/// What `auto` picks: the last of available_kernels() but avx512 (the one before it then: in the whole
/// cycle avx512 measured no faster than avx2, nn/README.md).
[[nodiscard]] Kernel best_kernel() noexcept;

/// Parses a `[gru] kernel` value: "auto" or a kernel's name. The error names
/// the accepted values, or says why a known kernel cannot run here.
struct KernelParse {
  std::optional<Kernel> kernel;
  std::string error;  ///< empty when kernel is set
};
[[nodiscard]] KernelParse parse_kernel(std::string_view text);

/// Sets the kernel that networks loaded from now on use (start-up only,
/// before the cyclic threads start). `k` must be available; false otherwise
/// (and nothing changes).
bool select_kernel(Kernel k) noexcept;

/// The kernel networks loaded now take (best_kernel() until select_kernel()).
[[nodiscard]] Kernel selected_kernel() noexcept;

namespace detail {

/// Largest hidden size a kernel takes (its scratch vectors are on the stack).
inline constexpr std::size_t kKernelMaxHidden = 256;

/// Rows per packed block: the largest of max_rows, ..., 16, 8 that divides n (n % 8 == 0).
[[nodiscard]] constexpr std::size_t kernel_block_rows(std::size_t n, std::size_t max_rows) noexcept {
  for (std::size_t b = max_rows; b > 8; b /= 2) {
    if (n % b == 0) {
      return b;
    }
  }
  return 8;
}

/// Where element (row, col) of a [rows x cols] matrix lies in its packed form:
/// row blocks of `block` rows, each block column-major (a column's `block`
/// values contiguous), so a block's pass reads the weights once, in order.
[[nodiscard]] constexpr std::size_t packed_index(std::size_t row, std::size_t col, std::size_t cols,
                                                 std::size_t block) noexcept {
  return ((row / block) * cols + col) * block + row % block;
}

/// One float GRU layer as the kernels see it (PyTorch's gate equations):
///   [r; z] = sigmoid(W_rz [x; h] + b_rz)              (2H rows, In + H columns)
///   n      = g(W_nx x + b_nx + r * (W_nh h + b_nh))    (g: tanh or leaky ReLU)
///   h'     = (1 - z) n + z h
/// Matrices packed by packed_index with block sizes block_rz (2H rows) and
/// block_n (H rows); all arrays, and gru_step's x and h, 32-byte aligned.
struct FloatLayerView {
  const float* w_rz;
  const float* w_nx;
  const float* w_nh;
  const float* b_rz;
  const float* b_nx;
  const float* b_nh;
  std::size_t in;      ///< columns of x
  std::size_t hidden;  ///< H, a multiple of 8, at most kKernelMaxHidden
  std::size_t block_rz;
  std::size_t block_n;
  bool tanh;  ///< false: leaky ReLU with `slope`
  float slope;
};

/// Where element (row, col) of an int16 [rows x cols] matrix (cols even) lies
/// in its packed form: row blocks of `block` rows; per block and column PAIR,
/// `block` rows x 2 columns interleaved, so that one multiply-add-pairs
/// (pmaddwd) takes two columns of 4 (sse2) or 8 (avx2) rows at once.
[[nodiscard]] constexpr std::size_t fixed_packed_index(std::size_t row, std::size_t col, std::size_t cols,
                                                       std::size_t block) noexcept {
  return (((row / block) * (cols / 2) + col / 2) * block + row % block) * 2 + col % 2;
}

/// Fixed-point formats the kernels share with gru_fixed.hpp.
inline constexpr int kFixedPreFrac = 12;    ///< Q3.12 pre-activations (the tables' input)
inline constexpr int kFixedGateFrac = 15;   ///< Q0.15 gates and table outputs
inline constexpr int kFixedTableShift = 7;  ///< Q12 input + 32768 -> one of 512 segments over [-8, 8)

/// One fixed-point GRU layer (gru_fixed.hpp has the number formats):
///   rz = sigmoid_table(((W_rz [x; h] + 2^(s_rz - 1)) >> s_rz) + b_rz)          Q15
///   n  = ((W_nx x + half) >> s_nx) + b_nx + ((r * clamp(nh) + 2^14) >> 15)      Q12
///        nh = ((W_nh h + half) >> s_nh) + b_nh
///   n  = tanh_table(n) >> (15 - act_frac), or leaky ReLU then >> (12 - act_frac)
///   h' = n + ((z (h - n) + 2^14) >> 15), saturated to int16
/// Integer arithmetic throughout: every kernel gives the same bits.
struct FixedLayerView {
  const std::int16_t* w_rz;  ///< fixed_packed_index, 2H rows, in + H columns
  const std::int16_t* w_nx;  ///< H rows, in columns
  const std::int16_t* w_nh;  ///< H rows, H columns
  const std::int32_t* b_rz;  ///< Q12
  const std::int32_t* b_nx;
  const std::int32_t* b_nh;
  const std::int32_t* sigmoid;  ///< 512-segment tables, (value << 16) | (slope & 0xFFFF), Q15
  const std::int32_t* tanh_table;
  int shift_rz, shift_nx, shift_nh;  ///< >= 1
  std::size_t in;                    ///< columns of x, even
  std::size_t hidden;                ///< H, a multiple of 8, at most kKernelMaxHidden
  std::size_t block_rz;
  std::size_t block_n;
  bool tanh;
  int act_frac;            ///< fraction bits of x and h
  std::int32_t slope_q15;  ///< leaky ReLU's slope
};

struct KernelTable {
  Kernel id;
  std::size_t max_block_rows;  ///< the packing this kernel wants (its accumulator registers)
  /// h = GRU(x, h) in place; x has view.in floats, h view.hidden.
  void (*gru_step)(const FloatLayerView& view, const float* x, float* h) noexcept;
  /// y[o] = sum_c w[o * cols + c] h[c] for o < rows (cols a multiple of 8, w and h 32-byte aligned).
  void (*dense)(const float* w, std::size_t rows, std::size_t cols, const float* h, float* y) noexcept;
  /// The fixed-point layer step: h = GRU(x, h) in place (x: view.in int16, h: view.hidden).
  void (*fixed_gru_step)(const FixedLayerView& view, const std::int16_t* x, std::int16_t* h) noexcept;
  /// y[o] = sum_c w[o * cols + c] h[c] in int32 (cols a multiple of 16, w and h 32-byte aligned).
  void (*fixed_dense)(const std::int16_t* w, std::size_t rows, std::size_t cols, const std::int16_t* h,
                      std::int32_t* y) noexcept;
};

/// Table lookup with linear interpolation, Q12 in (clamped to [-8, 8)), Q15
/// out: what every fixed-point kernel computes, one value at a time.
[[nodiscard]] std::int32_t fixed_lookup(const std::int32_t* table, std::int32_t q12) noexcept;

/// The table of the selected kernel.
[[nodiscard]] const KernelTable& selected_table() noexcept;

// One per kernel file (the x86 ones only in x86-64 builds, neon only in ARM ones).
extern const KernelTable kReferenceKernel;
extern const KernelTable kSse2Kernel;
extern const KernelTable kAvx2Kernel;
extern const KernelTable kAvx512Kernel;
extern const KernelTable kNeonKernel;

}  // namespace detail

}  // namespace velest::nn
