#pragma once
/// @file
/// Vehicle geometry the estimator needs. The values come from the car's
/// configuration file (app/config/fs-car.toml, table [vehicle]); the app parses
/// it and fills this struct. Origin at the centre of gravity, x forward, y left.

#include <array>
#include <cstdint>

#include "velest/estimation/samples.hpp"

namespace velest::estimation {

struct VehicleGeometry {
  /// Wheel centres from the CoG (m), order FL, FR, RL, RR.
  std::array<Vec2, kNumWheels> wheel_m{{{0.765, 0.6}, {0.765, -0.6}, {-0.765, 0.6}, {-0.765, -0.6}}};
  /// Dynamic rolling radius of each wheel (m).
  std::array<double, kNumWheels> wheel_radius_m{{0.231, 0.231, 0.231, 0.231}};
  /// IMU mounting points (lever arms) from the CoG (m), order IMU1, IMU2.
  std::array<Vec2, kNumImus> imu_m{{{0.10, 0.05}, {-0.35, -0.10}}};
  /// Velocity sensor mounting points from the CoG (m), order optical, GNSS.
  std::array<Vec2, kNumVelocitySources> velocity_sensor_m{{{1.10, 0.0}, {-0.20, 0.0}}};

  /// Wheelbase (m): front axle x minus rear axle x (mean of the two wheels of each axle).
  [[nodiscard]] double wheelbase_m() const noexcept {
    return 0.5 * (wheel_m[0].x + wheel_m[1].x) - 0.5 * (wheel_m[2].x + wheel_m[3].x);
  }
  /// Distance from the CoG to the front axle (m).
  [[nodiscard]] double lf_m() const noexcept { return 0.5 * (wheel_m[0].x + wheel_m[1].x); }
  /// Distance from the CoG to the rear axle (m), positive.
  [[nodiscard]] double lr_m() const noexcept { return -0.5 * (wheel_m[2].x + wheel_m[3].x); }
  /// Mean track width (m).
  [[nodiscard]] double track_m() const noexcept {
    return 0.5 * ((wheel_m[0].y - wheel_m[1].y) + (wheel_m[2].y - wheel_m[3].y));
  }
};

/// What is wrong with a geometry, if anything.
enum class GeometryError : std::uint8_t {
  kNone = 0,
  kNonFinite,          ///< a value is NaN or infinite
  kBadRadius,          ///< a wheel radius is not in (0.05, 1.0) m
  kWheelsNotAtCorners  ///< FL/FR not ahead of RL/RR, or left wheels not left of right wheels
};

/// Checks a geometry read from a configuration file.
[[nodiscard]] GeometryError validate(const VehicleGeometry& g) noexcept;

}  // namespace velest::estimation
