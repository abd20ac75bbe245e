#pragma once
/// @file
/// Decimal text of numbers for the replay's CSV, without printf: format_fixed() writes exactly what
/// printf("%.*f") writes (correctly rounded, ties to even, "-" on negative values and -0, nan, inf),
/// at a fraction of its cost, and CsvRow gathers a row in a fixed buffer for one write.

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <span>

namespace velest::app {

/// The longest text format_fixed() writes: "-" + 309 integer digits + "." + 9 decimals.
inline constexpr std::size_t kMaxFixedChars = 1 + 309 + 1 + 9;

/// Writes v with `decimals` (0 to 9) digits after the point into `out` (room for kMaxFixedChars,
/// no NUL), byte for byte as printf("%.*f", decimals, v) in the C locale. Returns the length.
[[nodiscard]] std::size_t format_fixed(double v, int decimals, char* out) noexcept;

/// One CSV row gathered in a fixed buffer, flushed to a stream when it would overflow and at end().
class CsvRow {
 public:
  explicit CsvRow(std::FILE* f) noexcept : f_{f} {}
  CsvRow(const CsvRow&) = delete;
  CsvRow& operator=(const CsvRow&) = delete;
  ~CsvRow() { end(); }

  /// ",v" (no comma before the row's first field) with `decimals` digits, as printf's "%.*f".
  void fixed(double v, int decimals) noexcept;
  /// fixed(v, decimals) for each v in turn (the number of decimals chosen once, not per value).
  void fixed(std::span<const double> vs, int decimals) noexcept;
  /// ",n" as printf's "%u".
  void uint(std::uint64_t n) noexcept;
  /// '\n' and the row to the stream.
  void end() noexcept;

 private:
  void room(std::size_t n) noexcept;
  template <std::size_t D>
  void fixed_each(std::span<const double> vs) noexcept;
  void sep() noexcept {
    if (!first_) {
      buf_[n_++] = ',';
    }
    first_ = false;
  }
  std::FILE* f_;
  std::array<char, 1024> buf_{};
  std::size_t n_{0};
  bool first_{true};
  bool ended_{false};
};

}  // namespace velest::app
