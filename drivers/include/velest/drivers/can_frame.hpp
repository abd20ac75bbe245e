#pragma once
/// @file
/// One classic CAN frame, independent of the operating system. The flag bits
/// in `id` are those of Linux `struct can_frame` (CAN_EFF_FLAG, CAN_RTR_FLAG,
/// CAN_ERR_FLAG), so the SocketCAN driver converts without lookup tables.

#include <array>
#include <cstdint>

namespace velest::drivers {

struct CanFrame {
  static constexpr std::uint32_t kEffFlag = 0x80000000U;  ///< 29-bit extended identifier
  static constexpr std::uint32_t kRtrFlag = 0x40000000U;  ///< remote transmission request
  static constexpr std::uint32_t kErrFlag = 0x20000000U;  ///< error frame (SocketCAN error message)
  static constexpr std::uint32_t kSffMask = 0x000007FFU;
  static constexpr std::uint32_t kEffMask = 0x1FFFFFFFU;
  static constexpr std::uint8_t kMaxLen = 8;

  std::uint32_t id{};  ///< identifier plus the flag bits above
  std::uint8_t len{};  ///< payload length 0..8 (the DLC)
  alignas(8) std::array<std::uint8_t, kMaxLen> data{};

  [[nodiscard]] constexpr bool extended() const noexcept { return (id & kEffFlag) != 0; }
  [[nodiscard]] constexpr bool remote() const noexcept { return (id & kRtrFlag) != 0; }
  [[nodiscard]] constexpr bool error() const noexcept { return (id & kErrFlag) != 0; }
  /// The identifier without flags (11 or 29 bits).
  [[nodiscard]] constexpr std::uint32_t arbitration_id() const noexcept {
    return extended() ? (id & kEffMask) : (id & kSffMask);
  }
  friend constexpr bool operator==(const CanFrame&, const CanFrame&) = default;
};
static_assert(sizeof(CanFrame) == 16, "CanFrame is 16 bytes, like struct can_frame");

}  // namespace velest::drivers
