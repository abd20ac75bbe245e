#include "velest/drivers/can_layout.hpp"

#include <cmath>

namespace velest::drivers {
namespace {

constexpr void store_le(std::array<std::uint8_t, 8>& d, std::uint64_t v) noexcept {
  for (std::size_t i = 0; i < 8; ++i) {
    d[i] = static_cast<std::uint8_t>(v >> (8U * i));
  }
}
constexpr void store_be(std::array<std::uint8_t, 8>& d, std::uint64_t v) noexcept {
  for (std::size_t i = 0; i < 8; ++i) {
    d[7 - i] = static_cast<std::uint8_t>(v >> (8U * i));
  }
}

constexpr std::array<std::uint8_t, 256> make_crc_table() noexcept {
  std::array<std::uint8_t, 256> t{};
  for (unsigned i = 0; i < 256; ++i) {
    unsigned c = i;
    for (int b = 0; b < 8; ++b) {
      c = ((c & 0x80U) != 0) ? ((c << 1U) ^ 0x1DU) : (c << 1U);
    }
    t[i] = static_cast<std::uint8_t>(c);
  }
  return t;
}
constexpr std::array<std::uint8_t, 256> kCrcTable = make_crc_table();

}  // namespace

int CanLayout::find(std::uint32_t id) const noexcept {
  int lo = 0;
  int hi = static_cast<int>(message_count) - 1;
  while (lo <= hi) {  // at most log2(kMaxMessages) + 1 steps
    const int mid = (lo + hi) / 2;
    const std::uint32_t mid_id = messages[static_cast<std::size_t>(mid)].id;
    if (mid_id == id) {
      return mid;
    }
    if (mid_id < id) {
      lo = mid + 1;
    } else {
      hi = mid - 1;
    }
  }
  return -1;
}

int CanLayout::index_of(MessageKind kind, std::uint8_t instance) const noexcept {
  for (std::size_t i = 0; i < message_count && i < kMaxMessages; ++i) {
    if (messages[i].kind == kind && messages[i].instance == instance) {
      return static_cast<int>(i);
    }
  }
  return -1;
}

void insert_raw(std::array<std::uint8_t, 8>& data, const SignalLayout& sig, std::int64_t raw) noexcept {
  const bool intel = sig.order == ByteOrder::kIntel;
  const PayloadWords words = PayloadWords::of(data);
  std::uint64_t word = intel ? words.le : words.be;
  const unsigned shift = sig.lsb_shift();
  const std::uint64_t mask = sig.mask();
  word &= ~(mask << shift);
  word |= (static_cast<std::uint64_t>(raw) & mask) << shift;
  if (intel) {
    store_le(data, word);
  } else {
    store_be(data, word);
  }
}

std::int64_t to_raw(const SignalLayout& sig, double physical) noexcept {
  double q = (physical - sig.offset) / sig.factor;
  if (std::isnan(q)) {
    q = 0.0;
  }
  if (q <= static_cast<double>(sig.raw_min)) {
    return sig.raw_min;
  }
  if (q >= static_cast<double>(sig.raw_max)) {
    return sig.raw_max;
  }
  const std::int64_t r = std::llround(q);
  return r < sig.raw_min ? sig.raw_min : (r > sig.raw_max ? sig.raw_max : r);
}

std::uint8_t crc8_j1850(const std::uint8_t* bytes, std::size_t n) noexcept {
  std::uint8_t c = 0xFF;
  for (std::size_t i = 0; i < n; ++i) {
    c = kCrcTable[static_cast<std::uint8_t>(c ^ bytes[i])];
  }
  return static_cast<std::uint8_t>(c ^ 0xFFU);
}

std::uint8_t frame_crc(std::uint32_t arbitration_id, const std::array<std::uint8_t, 8>& data, std::uint8_t dlc,
                       std::uint8_t crc_byte) noexcept {
  // crc8_j1850() over ID low byte, ID high byte and the payload without the CRC byte, without gathering
  // them in a buffer first (every decoded and encoded frame goes through here).
  std::uint8_t c = 0xFF;
  c = kCrcTable[static_cast<std::uint8_t>(c ^ (arbitration_id & 0xFFU))];
  c = kCrcTable[static_cast<std::uint8_t>(c ^ ((arbitration_id >> 8U) & 0xFFU))];
  const std::size_t n = dlc < data.size() ? dlc : data.size();
  for (std::size_t i = 0; i < n; ++i) {
    if (i != crc_byte) {
      c = kCrcTable[static_cast<std::uint8_t>(c ^ data[i])];
    }
  }
  return static_cast<std::uint8_t>(c ^ 0xFFU);
}

}  // namespace velest::drivers
