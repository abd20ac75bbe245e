#pragma once
/// @file
/// Typed sensor samples, SI units, monotonic timestamps in nanoseconds.
///
/// These are what the estimator consumes. Who fills them (the app's CAN
/// decoding, the feature extraction, a test) converts raw units first: motor
/// speed and torque are turned into wheel-side values through the gear ratio
/// before they become a WheelSample. Frame: x forward, y left, z up; angles and
/// rates positive counter-clockwise.

#include <array>
#include <cstddef>
#include <cstdint>

namespace velest::estimation {

/// Monotonic time in nanoseconds (CLOCK_MONOTONIC on the car, log time in replays).
using TimeNs = std::int64_t;

/// A 2-D vector in the car frame.
struct Vec2 {
  double x{0.0};
  double y{0.0};
};

/// The two IMUs of the car. IMU1 is the primary one (200 Hz), IMU2 the second (125 Hz).
enum class ImuId : std::uint8_t { kImu1 = 0, kImu2 = 1 };
inline constexpr std::size_t kNumImus = 2;

/// The four wheels, in the order used by every per-wheel array in velest.
enum class Wheel : std::uint8_t { kFL = 0, kFR = 1, kRL = 2, kRR = 3 };
inline constexpr std::size_t kNumWheels = 4;

/// True for the steered (front) wheels.
[[nodiscard]] constexpr bool is_front(std::size_t wheel_index) noexcept { return wheel_index < 2; }

/// The reference velocity sensors (validation and training targets only).
enum class VelocitySource : std::uint8_t { kOptical = 0, kGnss = 1 };
inline constexpr std::size_t kNumVelocitySources = 2;

/// One IMU reading: horizontal specific force and yaw rate at the IMU's mounting point, raw (biases included).
struct ImuSample {
  TimeNs t_ns{0};
  ImuId imu{ImuId::kImu1};
  double ax_m_s2{0.0};         ///< longitudinal acceleration (m/s^2)
  double ay_m_s2{0.0};         ///< lateral acceleration (m/s^2)
  double yaw_rate_rad_s{0.0};  ///< yaw rate (rad/s)
};

/// One wheel's speed and torque, both on the wheel side of the gearbox.
struct WheelSample {
  TimeNs t_ns{0};
  Wheel wheel{Wheel::kFL};
  double omega_rad_s{0.0};  ///< wheel angular speed (rad/s), positive rolling forward
  double torque_nm{0.0};    ///< wheel-side drive torque (N m), positive driving forward
};

/// Front road-wheel steering angle.
struct SteeringSample {
  TimeNs t_ns{0};
  double delta_rad{0.0};  ///< road-wheel angle of the front wheels (rad), positive left
};

/// A velocity sensor's reading, in the car frame at the sensor's mounting point.
struct VelocitySample {
  TimeNs t_ns{0};
  VelocitySource source{VelocitySource::kOptical};
  double vx_m_s{0.0};  ///< (m/s)
  double vy_m_s{0.0};  ///< (m/s)
};

/// Index helpers for per-sensor arrays.
[[nodiscard]] constexpr std::size_t index(ImuId id) noexcept { return static_cast<std::size_t>(id); }
[[nodiscard]] constexpr std::size_t index(Wheel w) noexcept { return static_cast<std::size_t>(w); }
[[nodiscard]] constexpr std::size_t index(VelocitySource s) noexcept { return static_cast<std::size_t>(s); }

}  // namespace velest::estimation
