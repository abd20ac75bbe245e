#pragma once
/// @file
/// Road surfaces: grip, tyre stiffness, vertical load disturbances (bumps) and
/// the chassis vibration that the IMUs pick up.

#include <array>
#include <cstdint>
#include <optional>
#include <string_view>

namespace velest::sim {

enum class SurfaceKind : std::uint8_t { kFlat = 0, kGravel = 1, kBumpy = 2, kWet = 3 };
inline constexpr std::size_t kSurfaceKinds = 4;

struct Surface {
  SurfaceKind kind;
  std::string_view name;            ///< as written in the truth file and the manifest
  double grip_scale;                ///< multiplies the tyre friction coefficients [-]
  double stiffness_scale;           ///< multiplies the Magic Formula B factors [-]
  double bump_load_rms;             ///< vertical load disturbance, RMS share of the wheel load [-]
  double bump_bandwidth_hz;         ///< corner frequency of the load disturbance [Hz]
  double vibration_m_s2;            ///< broadband chassis vibration seen by the IMUs, RMS [m/s^2]
  double vibration_rad_s;           ///< broadband yaw-rate vibration seen by the gyros, RMS [rad/s]
  double rolling_resistance_scale;  ///< multiplies the rolling resistance [-]
};

/// [calib] grip ratios of slicks on the four surfaces (wet: wet asphalt with rain
/// tyres; gravel: loose gravel on a hard base; bumpy: patched asphalt).
inline constexpr std::array<Surface, kSurfaceKinds> kSurfaces{{
    {SurfaceKind::kFlat, "flat", 1.00, 1.00, 0.00, 0.0, 0.06, 0.0015, 1.0},
    {SurfaceKind::kGravel, "gravel", 0.62, 0.65, 0.06, 8.0, 0.25, 0.0040, 2.5},
    {SurfaceKind::kBumpy, "bumpy", 0.95, 0.95, 0.15, 4.0, 0.35, 0.0050, 1.3},
    {SurfaceKind::kWet, "wet", 0.72, 0.90, 0.00, 0.0, 0.06, 0.0015, 1.1},
}};

constexpr const Surface& surface(SurfaceKind k) { return kSurfaces.at(static_cast<std::size_t>(k)); }

constexpr std::optional<SurfaceKind> parse_surface(std::string_view name) {
  for (const auto& s : kSurfaces) {
    if (s.name == name) {
      return s.kind;
    }
  }
  return std::nullopt;
}

}  // namespace velest::sim
