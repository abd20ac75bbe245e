#pragma once
/// @file
/// The weights file (`*.vnn`): what tools/train/export.py writes and the
/// app loads at start-up. Little-endian throughout; version 2 (version 1 is
/// the same up to and including the dense layer, then the checksum):
///
/// | field | type |
/// |---|---|
/// | magic | 8 bytes `VELESTNN` |
/// | version | u32 = 2 (1 still reads: no variance head, no input ranges) |
/// | n_inputs, n_outputs, n_layers | u32 each (n_layers 1..kMaxLayers) |
/// | hidden size of each layer | u32 x n_layers |
/// | candidate activation | u32: 0 tanh, 1 leaky-ReLU |
/// | leaky-ReLU negative slope | f32 (written also for tanh) |
/// | sample rate | f32, Hz (the rate the inputs were resampled to) |
/// | input names, then output names | each: u8 length, that many bytes (features.hpp names) |
/// | input mean, input std | f32 x n_inputs each; x_n = (x - mean) / std |
/// | output mean, output std | f32 x n_outputs each; y = y_n * std + mean |
/// | per layer l: W_ih [3H x I_l], W_hh [3H x H], b_ih [3H], b_hh [3H] | f32, row-major, gate blocks r, z, n |
/// | dense W [n_outputs x H_last], b [n_outputs] | f32 row-major |
/// | version 2: flags | u32: bit 0 = a variance head, bit 1 = trained on mirror images too; other bits 0 |
/// | version 2: input min, input max | f32 x n_inputs each: each input's range in the training data (raw units) |
/// | version 2, variance head: W_var [n_outputs x H_last], b_var [n_outputs] | f32 row-major |
/// | version 2, variance head: variance scale | f32 x n_outputs, > 0 (the calibration; 1 = none) |
/// | CRC-32 of every byte before it | u32 (crc32.hpp) |
///
/// The GRU cell (PyTorch's equations, with the candidate activation g):
///   r = s(W_ir x + b_ir + W_hr h + b_hr),  z = s(W_iz x + b_iz + W_hz h + b_hz)
///   n = g(W_in x + b_in + r * (W_hn h + b_hn)),  h' = (1 - z) * n + z * h
/// Output dropout is a training-time layer only; the file has none.
///
/// The variance head (tools/train/model.py, `--loss nll|beta_nll`) reads the
/// same last hidden state h as the dense layer: s = W_var h + b_var is the
/// log-variance of the normalised output, so output o's variance in its own
/// units is exp(clamp(s_o, -30, 30)) * output_std_o^2 * scale_o.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "velest/nn/features.hpp"

namespace velest::nn {

inline constexpr std::array<char, 8> kWeightsMagic{'V', 'E', 'L', 'E', 'S', 'T', 'N', 'N'};
inline constexpr std::uint32_t kWeightsVersion = 2;        ///< the version written
inline constexpr std::uint32_t kWeightsOldestVersion = 1;  ///< the oldest version read
inline constexpr std::uint32_t kWeightsFlagVariance = 1;   ///< version 2 flags: bit 0, a variance head
/// Version 2 flags, bit 1: the network was trained on the drives' left-right mirror images too (train.py
/// --augment-mirror; features.hpp's kMirror* tables), so that it is as good on a mirrored drive as on the
/// drive: the app may average it with its mirror image (app::EstimatorConfig::gru_mirror_average).
inline constexpr std::uint32_t kWeightsFlagMirror = 2;
inline constexpr std::size_t kMaxLayers = 4;
inline constexpr std::size_t kMaxHidden = 1024;

/// Candidate activation of the GRU cell (the gates are always sigmoids).
enum class Activation : std::uint32_t { tanh = 0, leaky_relu = 1 };

[[nodiscard]] constexpr std::string_view name(Activation a) noexcept {
  return a == Activation::tanh ? "tanh" : "leaky_relu";
}

enum class LoadErrorCode : std::uint8_t {
  io,              ///< the file cannot be opened or read
  truncated,       ///< the file ends before a field
  bad_magic,       ///< not a velest weights file
  bad_version,     ///< a version this build cannot read
  bad_checksum,    ///< CRC-32 mismatch
  bad_value,       ///< a field has an impossible value (size 0, unknown activation, std <= 0, NaN weight)
  trailing_bytes,  ///< bytes after the checksum
  unknown_name,    ///< an input or output name that features.hpp does not know
  architecture,    ///< the network compiled into the app has another shape
  missing_signal,  ///< a feature the app cannot build
  sample_rate,     ///< the model was trained at another rate than the app runs
};

/// Why a weights file was refused: a code for programs and a message for people
/// ("weights.vnn: bad checksum: stored 0x..., computed 0x...").
struct LoadError {
  LoadErrorCode code;
  std::string message;
};

/// One GRU layer as stored (PyTorch layout).
struct GruLayerWeights {
  std::size_t input_size = 0;
  std::size_t hidden_size = 0;
  std::vector<float> w_ih;  ///< [3H x input_size], r, z, n
  std::vector<float> w_hh;  ///< [3H x H]
  std::vector<float> b_ih;  ///< [3H]
  std::vector<float> b_hh;  ///< [3H]
};

/// A parsed weights file. Start-up only (it owns vectors); the networks copy
/// what they need into their static storage.
struct ModelSpec {
  Activation activation = Activation::tanh;
  float leaky_slope = 0.0F;
  float sample_rate_hz = 0.0F;
  std::vector<Signal> inputs;
  std::vector<Output> outputs;
  std::vector<float> input_mean, input_std, output_mean, output_std;
  std::vector<GruLayerWeights> layers;
  std::vector<float> dense_w;  ///< [n_outputs x H_last]
  std::vector<float> dense_b;  ///< [n_outputs]
  /// Each input's range in the training data (raw units); a version 1 file
  /// has none: [lowest float, max float], which every finite input is inside.
  std::vector<float> input_min, input_max;
  bool has_variance = false;                ///< the file has a variance head (version 2 only)
  std::vector<float> var_w;                 ///< [n_outputs x H_last]: log-variance of the normalised outputs
  std::vector<float> var_b;                 ///< [n_outputs]
  std::vector<float> var_scale;             ///< [n_outputs], > 0: calibration factor on the variance
  bool mirror_trained = false;              ///< trained on the mirror images too (version 2 only)
  std::uint32_t version = kWeightsVersion;  ///< as read; serialize_weights writes this version (1 or 2)

  [[nodiscard]] std::string describe() const;  ///< "GRU(13->64)+Dense(64->5)+Variance, tanh, 200 Hz"
};

/// Parses a weights file held in memory. `origin` names it in messages.
[[nodiscard]] std::optional<LoadError> parse_weights(std::span<const std::uint8_t> bytes, std::string_view origin,
                                                     ModelSpec& out);

/// Reads and parses a weights file.
[[nodiscard]] std::optional<LoadError> load_weights_file(const std::string& path, ModelSpec& out);

/// Serialises a model (the inverse of parse_weights; used by tests and tools).
[[nodiscard]] std::vector<std::uint8_t> serialize_weights(const ModelSpec& spec);

/// Checks that an application can run `spec`: every input is in `available`
/// and the rate matches `app_rate_hz` (to 0.1%). `origin` names the file.
[[nodiscard]] std::optional<LoadError> check_runnable(const ModelSpec& spec, SignalSet available, float app_rate_hz,
                                                      std::string_view origin);

}  // namespace velest::nn
