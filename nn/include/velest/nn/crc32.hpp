#pragma once
/// @file
/// CRC-32 (IEEE 802.3, reflected polynomial 0xEDB88320, initial value and
/// final XOR 0xFFFFFFFF): the checksum of the weights and feature files. The
/// same as zlib's crc32() and Python's zlib.crc32(), which the export script
/// uses.

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

namespace velest::nn {

namespace detail {
inline constexpr std::array<std::uint32_t, 256> kCrc32Table = [] {
  std::array<std::uint32_t, 256> t{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int k = 0; k < 8; ++k) {
      c = (c & 1U) != 0 ? 0xEDB88320U ^ (c >> 1U) : c >> 1U;
    }
    t[i] = c;
  }
  return t;
}();
}  // namespace detail

/// Continues a CRC: crc32(b, crc32(a)) == crc32(a ++ b).
[[nodiscard]] constexpr std::uint32_t crc32(std::span<const std::uint8_t> data, std::uint32_t crc = 0) noexcept {
  crc = ~crc;
  for (const std::uint8_t b : data) {
    crc = detail::kCrc32Table[(crc ^ b) & 0xFFU] ^ (crc >> 8U);
  }
  return ~crc;
}

}  // namespace velest::nn
