#pragma once
/// @file
/// The feature file (`*.vfeat`): one drive resampled onto a uniform grid (the
/// app's zero-order hold, 200 Hz by default): the network's inputs and the
/// training targets, one row per time step. Written by the C++ feature tool
/// (tools/features, through this header), read by tools/train (Python,
/// velest_formats.py) and by C++ tests. Little-endian; version 1:
///
/// | field | type |
/// |---|---|
/// | magic | 8 bytes `VELESTFT` |
/// | version | u32 = 1 |
/// | sample rate | f64, Hz |
/// | time of row 0 | f64, s |
/// | rows | u64 |
/// | columns | u32 |
/// | per column: name, unit | u8 length + bytes each |
/// | meta | u16 length + bytes: free text, `key=value` lines (source, seed, reserved, surface, ...) |
/// | data | f32 [rows x columns], row-major |
/// | CRC-32 of every byte before it | u32 |
///
/// Column names: input signals by their features.hpp names (`imu1_ax`, ...),
/// targets `target.<output>` (the reference pipeline's), ground truth
/// `truth.<output>` (simulator only), and any other `[a-z0-9_.]` name
/// (ignored by training). A file may hold any subset of the signals: training
/// picks the features its configuration names and refuses files that lack one.
/// Meta `reserved=true` (copied from velest-sim's truth file): one of velest's held-out or
/// benchmark drives (tools/sim/include/velest/sim/reserved_seeds.hpp); tools/train refuses it.
/// NaN in a cell means "no value" (e.g. before the first sample of a sensor);
/// training drops windows that contain one.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "velest/nn/features.hpp"
#include "velest/nn/weights.hpp"

namespace velest::nn {

inline constexpr std::array<char, 8> kFeatureMagic{'V', 'E', 'L', 'E', 'S', 'T', 'F', 'T'};
inline constexpr std::uint32_t kFeatureVersion = 1;

struct FeatureColumn {
  std::string name;
  std::string unit;
};

/// A drive in memory (off-car tools only: it owns vectors).
struct FeatureTable {
  double sample_rate_hz = 200.0;
  double t0_s = 0.0;
  std::vector<FeatureColumn> columns;
  std::string meta;
  std::vector<float> data;  ///< rows x columns, row-major

  [[nodiscard]] std::size_t rows() const noexcept { return columns.empty() ? 0 : data.size() / columns.size(); }
  [[nodiscard]] std::optional<std::size_t> column(std::string_view name) const noexcept;
  [[nodiscard]] float at(std::size_t row, std::size_t col) const noexcept { return data[row * columns.size() + col]; }
  /// Appends one row; `row.size()` must equal the number of columns.
  void append_row(std::span<const float> row);
};

/// Columns for `inputs`, `target.<o>` for each of `targets`, `truth.<o>` for
/// each of `truth`, with their units from features.hpp.
[[nodiscard]] std::vector<FeatureColumn> standard_columns(std::span<const Signal> inputs,
                                                          std::span<const Output> targets,
                                                          std::span<const Output> truth);

[[nodiscard]] std::vector<std::uint8_t> encode_feature_file(const FeatureTable& table);
[[nodiscard]] std::optional<LoadError> decode_feature_file(std::span<const std::uint8_t> bytes, std::string_view origin,
                                                           FeatureTable& out);
[[nodiscard]] std::optional<LoadError> write_feature_file(const std::string& path, const FeatureTable& table);
[[nodiscard]] std::optional<LoadError> read_feature_file(const std::string& path, FeatureTable& out);

}  // namespace velest::nn
