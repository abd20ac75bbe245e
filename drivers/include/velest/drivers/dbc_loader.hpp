#pragma once
/// @file
/// Run-time CAN layout: a car's own DBC plus a signal mapping, loaded once at
/// start-up into the same flat CanLayout tables that velest's generated layout
/// uses, so a team can run velest on its CAN layout without recompiling. The
/// Decoder/Encoder then run unchanged (no parsing, no allocation in the loop).
///
/// Mapping file, one line per velest signal (`#` starts a comment):
///
///     # <Struct>[<instance>].<signal> = <DBC message>.<DBC signal> [* <scale>] [+ <offset>]
///     Imu1.ax_mps2        = IMU_CHASSIS.AccX * 9.80665      # their g -> velest's m/s^2
///     Imu1.counter        = IMU_CHASSIS.Alive               # optional: alive counter
///     Imu1.crc            = IMU_CHASSIS.Crc                 # optional: velest's CRC-8 scheme only
///     Inverter[2].motor_speed_rpm = INV_RL_STATUS.n_actual
///
/// Struct and signal names are velest's (velest_db.hpp, e.g. `Inverter.motor_torque_nm`);
/// physical = (raw * factor + offset) * scale + offset2. Every velest signal of
/// a mapped struct that the mapping leaves out decodes as 0 (SignalLayout::present = false).
/// With an empty mapping the DBC's own VelestStruct/VelestInstance attributes and
/// signal names are used (that is how drivers/velest.dbc maps itself).
/// Limits: classic CAN (DLC <= 8); no multiplexed signals; one velest struct
/// instance per DBC message; CRCs must be velest's CRC-8 J1850 over one whole byte.

#include <array>
#include <cstddef>
#include <string_view>

#include "velest/drivers/can_layout.hpp"

namespace velest::drivers {

struct LayoutLoadError {
  enum class Where : unsigned char { kNone, kDbc, kMapping, kFile };
  Where where{Where::kNone};
  std::size_t line{};               ///< 1-based line of the DBC or mapping text (0: not line-specific)
  std::array<char, 200> message{};  ///< NUL-terminated
  [[nodiscard]] std::string_view text() const noexcept { return message.data(); }
};

/// Parses `dbc` and `mapping` into `out`. False (and `err` says where and why) on any error; `out` is then unchanged.
/// Start-up only: allocates while parsing.
[[nodiscard]] bool load_can_layout(std::string_view dbc, std::string_view mapping, CanLayout& out,
                                   LayoutLoadError& err);
/// Same, from files (mapping_path may be nullptr or "" for the DBC's own attributes).
[[nodiscard]] bool load_can_layout_files(const char* dbc_path, const char* mapping_path, CanLayout& out,
                                         LayoutLoadError& err);

}  // namespace velest::drivers
