// format_fixed() against printf("%.*f"), byte for byte: the replay's CSV must not change when it
// stops calling printf (the fast path's rounding near half-integers, ties, signs, specials).
#include "velest/app/fixed_format.hpp"

#include <gtest/gtest.h>

#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <span>
#include <string>

namespace {

using velest::app::format_fixed;
using velest::app::kMaxFixedChars;

std::string printf_fixed(double v, int d) {
  std::array<char, 400> b{};
  const int n = std::snprintf(b.data(), b.size(), "%.*f", d, v);
  return {b.data(), static_cast<std::size_t>(n)};
}

std::string ours(double v, int d) {
  std::array<char, kMaxFixedChars> b{};
  return {b.data(), format_fixed(v, d, b.data())};
}

void expect_same(double v) {
  for (int d = 0; d <= 9; ++d) {
    ASSERT_EQ(ours(v, d), printf_fixed(v, d)) << "v = " << std::hexfloat << v << ", decimals " << d;
  }
}

TEST(FixedFormat, SpecialValuesAndSigns) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
  for (const double v : {0.0, -0.0, kInf, -kInf, kNan, -kNan, 1e-300, -1e-300, 5e-324, -3e-7, 1e300, -1.7e308,
                         std::numeric_limits<double>::max(), 0x1p52, 0x1p53, 0x1p51 + 0.5, 9007199254740993.0}) {
    expect_same(v);
  }
}

TEST(FixedFormat, TiesRoundToEvenAsPrintfDoes) {
  // Dyadic values exactly halfway between two outputs at some number of decimals.
  for (int k = 1; k < 40; ++k) {
    expect_same(std::ldexp(1.0, -k));
    expect_same(std::ldexp(3.0, -k));
    expect_same(-std::ldexp(5.0, -k));
    expect_same(2.5 + std::ldexp(1.0, -k));
  }
  for (int i = 0; i < 2000; ++i) {
    expect_same(static_cast<double>(i) + 0.5);
    expect_same(static_cast<double>(i) * 0.125);
    expect_same(static_cast<double>(i) * 0.0078125 - 7.0);
  }
}

TEST(FixedFormat, NearHalfIntegersAndRandomValues) {
  std::uint64_t s = 0x9E3779B97F4A7C15ULL;
  const auto next = [&s] {
    s ^= s << 13U;
    s ^= s >> 7U;
    s ^= s << 17U;
    return s;
  };
  for (int i = 0; i < 40000; ++i) {
    // Random magnitudes from 1e-12 to 1e12, both signs.
    const double u = static_cast<double>(next() >> 11U) * 0x1p-53;
    const double e = -12.0 + 24.0 * static_cast<double>(next() >> 11U) * 0x1p-53;
    const double v = ((next() & 1U) != 0 ? -1.0 : 1.0) * u * std::pow(10.0, e);
    expect_same(v);
    // The neighbours of a decimal half-integer at 6 and 3 decimals: the fast path's hard cases.
    const double h6 = (std::floor(v * 1e6) + 0.5) / 1e6;
    expect_same(h6);
    expect_same(std::nextafter(h6, 0.0));
    expect_same(std::nextafter(h6, 1e300));
    const double h3 = (std::floor(v * 1e3) + 0.5) / 1e3;
    expect_same(h3);
    expect_same(std::nextafter(h3, -1e300));
  }
  for (int i = 0; i < 40000; ++i) {  // any bit pattern (NaN payloads, subnormals, huge values)
    expect_same(std::bit_cast<double>(next()));
  }
}

// Every six-digit fraction, through the fast path's three pairs from one product, after integer parts of
// one, two and more digits and both signs.
TEST(FixedFormat, EverySixDigitFraction) {
  for (int k = 0; k < 1'000'000; ++k) {
    const double f = static_cast<double>(k) / 1e6;
    const double v = (k % 3 == 0 ? 7.0 : (k % 3 == 1 ? -42.0 : 123456.0)) + (k % 3 == 1 ? -f : f);
    ASSERT_EQ(ours(v, 6), printf_fixed(v, 6)) << "v = " << std::hexfloat << v;
  }
}

TEST(FixedFormat, CsvRowWritesWhatPrintfWrites) {
  std::FILE* f = std::tmpfile();
  ASSERT_NE(f, nullptr);
  {
    velest::app::CsvRow row{f};
    row.fixed(12.3456789, 3);
    row.uint(4294967295U);
    for (int i = 0; i < 40; ++i) {  // longer than the row buffer: flushed on the way
      row.fixed(1e300 * (i % 2 == 0 ? 1.0 : -1.0), 6);
    }
    row.uint(0);
    // a span of values at once, for each number of decimals (3 and 6 by their own instances)
    const std::array<double, 5> vs{{-0.0, 2.5e-7, -123.4567895, 1e300, std::nan("")}};
    for (int d = 0; d <= 9; ++d) {
      row.fixed(std::span<const double>{vs}, d);
    }
    row.end();
  }
  std::string want = printf_fixed(12.3456789, 3) + ",4294967295";
  for (int i = 0; i < 40; ++i) {
    want += "," + printf_fixed(1e300 * (i % 2 == 0 ? 1.0 : -1.0), 6);
  }
  want += ",0";
  for (int d = 0; d <= 9; ++d) {
    for (const double v : {-0.0, 2.5e-7, -123.4567895, 1e300, std::nan("")}) {
      want += "," + printf_fixed(v, d);
    }
  }
  want += "\n";
  std::rewind(f);
  std::string got(want.size() + 10, '\0');
  got.resize(std::fread(got.data(), 1, got.size(), f));
  std::fclose(f);
  EXPECT_EQ(got, want);
}

}  // namespace
