#pragma once
/// @file
/// The bit layout of CAN messages as flat tables: where each signal sits in the
/// payload, its scaling and its allowed range in raw units. The codec reads
/// behaviour from these tables, not from branches, so the same code decodes
/// velest's own database (default_layout(), generated from drivers/velest.dbc)
/// and a car's database loaded at start-up (dbc_loader.hpp).

#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string_view>

#include "velest/drivers/can_frame.hpp"
#include "velest/drivers/velest_db.hpp"
#include "velest/platform/realtime.hpp"

namespace velest::drivers {

enum class ByteOrder : std::uint8_t {
  kIntel,     ///< little endian, DBC `@1`: start bit is the least significant bit
  kMotorola,  ///< big endian, DBC `@0`: start bit is the most significant bit (DBC numbering)
};

/// One signal: physical = raw * factor + offset, valid when raw_min <= raw <= raw_max.
struct SignalLayout {
  std::int64_t raw_min{};  ///< smallest allowed raw value (from the DBC's [min|max])
  std::int64_t raw_max{};  ///< largest allowed raw value
  double factor{1.0};
  double offset{0.0};
  std::uint8_t start_bit{};
  std::uint8_t length{};  ///< 1..64 bits
  ByteOrder order{ByteOrder::kIntel};
  bool is_signed{};
  bool present{};  ///< false: the frame does not carry this signal (decodes as 0)

  [[nodiscard]] constexpr double physical(std::int64_t raw) const noexcept {
    return static_cast<double>(raw) * factor + offset;
  }
  /// The low `length` bits set.
  [[nodiscard]] constexpr std::uint64_t mask() const noexcept {
    return length >= 64 ? ~std::uint64_t{0} : ((std::uint64_t{1} << length) - 1U);
  }
  /// Shift of the signal's least significant bit in its payload word (PayloadWords: `le` for Intel,
  /// `be` for Motorola). Intel: the start bit is the LSB. Motorola: DBC numbers the start (most
  /// significant) bit as byte * 8 + bit-in-byte, so its position counted from the word's top is
  /// byte * 8 + 7 - bit-in-byte.
  [[nodiscard]] constexpr unsigned lsb_shift() const noexcept {
    if (order == ByteOrder::kIntel) {
      return start_bit;
    }
    const unsigned msb_from_top = (start_bit / 8U) * 8U + (7U - start_bit % 8U);
    return 64U - msb_from_top - length;
  }
};

inline constexpr std::size_t kMaxMessages = 32;
inline constexpr std::size_t kNameLen = 32;
using Name = std::array<char, kNameLen>;

/// A name for the tables, truncated to kNameLen - 1 characters.
[[nodiscard]] constexpr Name fixed_name(std::string_view s) noexcept {
  Name n{};
  for (std::size_t i = 0; i < s.size() && i + 1 < kNameLen; ++i) {
    n[i] = s[i];
  }
  return n;
}
[[nodiscard]] constexpr std::string_view name_view(const Name& n) noexcept {
  std::size_t len = 0;
  while (len < kNameLen && n[len] != '\0') {
    ++len;
  }
  return {n.data(), len};
}

/// One frame: its identifier, which velest message it carries, and where.
struct MessageLayout {
  Name name{};
  std::uint32_t id{};  ///< with CanFrame::kEffFlag for a 29-bit identifier
  MessageKind kind{};
  std::uint8_t instance{};  ///< which of the struct's frames (0 for single-frame structs)
  std::uint8_t dlc{8};
  std::uint16_t cycle_ms{};                         ///< transmission period, 0 if not periodic
  std::uint8_t signal_count{};                      ///< == signal_count(kind)
  SignalLayout counter{};                           ///< alive counter (present = false: none)
  SignalLayout crc{};                               ///< CRC-8 byte (present = false: none)
  std::array<SignalLayout, kMaxSignals> signals{};  ///< canonical order of `kind`
};

/// A whole CAN database as flat tables. Messages sorted by id.
struct CanLayout {
  std::uint8_t message_count{};
  std::array<MessageLayout, kMaxMessages> messages{};

  /// Index of the message with identifier `id` (flags as in CanFrame::id, RTR/ERR ignored by callers), or -1.
  VELEST_RT [[nodiscard]] int find(std::uint32_t id) const noexcept;
  /// Index of the frame carrying `kind`/`instance`, or -1.
  VELEST_RT [[nodiscard]] int index_of(MessageKind kind, std::uint8_t instance) const noexcept;
};

/// velest's own database, generated from drivers/velest.dbc (velest_db_layout.cpp).
[[nodiscard]] const CanLayout& default_layout() noexcept;

/// A payload's 8 bytes as one word: `le` little endian (byte 0 lowest), `be` big endian (byte 0 highest).
/// Loaded once per frame, then every signal is a shift and a mask of one of them.
struct PayloadWords {
  std::uint64_t le{};
  std::uint64_t be{};

  VELEST_RT [[nodiscard]] static PayloadWords of(const std::array<std::uint8_t, 8>& data) noexcept {
    std::uint64_t w = 0;
    std::memcpy(&w, data.data(), sizeof w);
    if constexpr (std::endian::native == std::endian::big) {
      return {__builtin_bswap64(w), w};
    } else {
      return {w, __builtin_bswap64(w)};
    }
  }
};

/// Raw bits of `sig` in a payload (sign-extended when signed).
VELEST_RT [[nodiscard]] inline std::int64_t extract_raw(const PayloadWords& words, const SignalLayout& sig) noexcept {
  const std::uint64_t mask = sig.mask();
  std::uint64_t u = ((sig.order == ByteOrder::kIntel ? words.le : words.be) >> sig.lsb_shift()) & mask;
  if (sig.is_signed && sig.length < 64 && ((u >> (sig.length - 1U)) & 1U) != 0) {
    u |= ~mask;
  }
  return static_cast<std::int64_t>(u);
}
/// Raw bits of `sig` in `data` (sign-extended when signed).
VELEST_RT [[nodiscard]] inline std::int64_t extract_raw(const std::array<std::uint8_t, 8>& data,
                                                        const SignalLayout& sig) noexcept {
  return extract_raw(PayloadWords::of(data), sig);
}
/// Writes the low `sig.length` bits of `raw` into `data`; other bits untouched.
VELEST_RT void insert_raw(std::array<std::uint8_t, 8>& data, const SignalLayout& sig, std::int64_t raw) noexcept;
/// Raw value for a physical value: rounded, clamped to [raw_min, raw_max]; NaN gives the raw value nearest 0.
VELEST_RT [[nodiscard]] std::int64_t to_raw(const SignalLayout& sig, double physical) noexcept;

/// CRC-8 SAE J1850 (polynomial 0x1D, init 0xFF, final XOR 0xFF).
VELEST_RT [[nodiscard]] std::uint8_t crc8_j1850(const std::uint8_t* bytes, std::size_t n) noexcept;
/// velest's frame CRC: CRC-8 J1850 over (ID low byte, ID high byte, every payload byte except the CRC byte).
VELEST_RT [[nodiscard]] std::uint8_t frame_crc(std::uint32_t arbitration_id, const std::array<std::uint8_t, 8>& data,
                                               std::uint8_t dlc, std::uint8_t crc_byte) noexcept;

}  // namespace velest::drivers
