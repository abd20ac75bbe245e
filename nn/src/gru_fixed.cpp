#include "velest/nn/gru_fixed.hpp"

#include <cmath>

namespace velest::nn::fixed {

const Tables& tables() noexcept {
  static const Tables t = [] {
    Tables r{};
    auto fill = [](Table& tab, auto f) {
      auto q15 = [&](int i) {
        const double x = -8.0 + static_cast<double>(i) / 32.0;
        return static_cast<std::int32_t>(std::lround(f(x) * 32767.0));
      };
      for (int i = 0; i < kTableSegments; ++i) {
        const std::int32_t v = q15(i);
        const std::int32_t slope = q15(i + 1) - v;
        tab[static_cast<std::size_t>(i)] = static_cast<std::int32_t>((static_cast<std::uint32_t>(v) << 16U) |
                                                                     (static_cast<std::uint32_t>(slope) & 0xFFFFU));
      }
    };
    fill(r.sigmoid, [](double x) { return 1.0 / (1.0 + std::exp(-x)); });
    fill(r.tanh, [](double x) { return std::tanh(x); });
    return r;
  }();
  return t;
}

std::optional<int> weight_frac_bits(float max_abs, float max_row_l1) noexcept {
  for (int f = 15; f >= 1; --f) {
    const double s = std::ldexp(1.0, f);
    if (static_cast<double>(max_abs) * s <= 32767.0 &&
        static_cast<double>(max_row_l1) * s * 32768.0 < 2147483647.0 - 32768.0) {
      return f;
    }
  }
  return std::nullopt;
}

std::int16_t quantize(float v, int frac) noexcept {
  const double q = std::round(std::ldexp(static_cast<double>(v), frac));
  return static_cast<std::int16_t>(std::clamp(q, -32767.0, 32767.0));
}

}  // namespace velest::nn::fixed
