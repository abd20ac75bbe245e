#pragma once
// Test helper: a kinematic drive generator and a runner that pushes its sensor
// samples at their real rates through the zero-order hold into the MKF.
// The real vehicle simulator lives in tools/sim; this one is deliberately
// simple and exact, so tests know the true state at every grid instant.

#include <cstdint>
#include <variant>
#include <vector>

#include "velest/estimation/mkf.hpp"
#include "velest/estimation/samples.hpp"
#include "velest/estimation/vehicle.hpp"
#include "velest/estimation/zoh.hpp"

namespace velest::estimation::test {

struct TruthPoint {
  TimeNs t_ns{0};
  double vx{0.0}, vy{0.0}, r{0.0}, ax{0.0}, ay{0.0};
};

using SensorEvent = std::variant<ImuSample, WheelSample, SteeringSample, VelocitySample>;

struct SyntheticConfig {
  double duration_s{20.0};
  double standstill_s{2.0};  ///< at rest first (bias calibration)
  double accel_m_s2{5.0};    ///< launch acceleration
  double cruise_m_s{14.0};
  double yaw_amp_rad_s{0.8};  ///< cornering: r = amp sin(2 pi t / period) after reaching cruise speed
  double yaw_period_s{6.0};
  double rear_slip_rad{0.0};  ///< extra rear-axle sideslip angle per (rad/s of r): vy = r lr + k r vx
  bool noise{true};
  std::uint32_t seed{1};
  std::array<ImuBias, kNumImus> bias{{{0.15, -0.10, 0.010, true}, {-0.20, 0.12, -0.008, true}}};
  double imu_accel_noise{0.08}, imu_gyro_noise{0.003}, wheel_omega_noise{0.15}, torque_noise{2.0};
  double steer_noise{0.002}, velocity_noise{0.03};
  /// Each IMU's latency: the sample stamped t measured the car at t minus this (s).
  std::array<double, kNumImus> imu_latency_s{{0.0, 0.0}};
  double imu2_freeze_at_s{-1.0};      ///< >= 0: IMU2 freezes here
  bool imu2_freeze_stops{false};      ///< true: IMU2 stops sending; false: keeps sending its last values
  double imu2_frozen_offset_ay{0.0};  ///< offset added to the frozen ay (a stuck, wrong value)
  double slip_b{12.0}, slip_c{1.65}, slip_d{1.5}, mass_kg{190.0};
};

struct SyntheticDrive {
  std::vector<TruthPoint> truth;    ///< at every 5 ms grid instant
  std::vector<SensorEvent> events;  ///< in time order
};

SyntheticDrive make_drive(const SyntheticConfig& c, const VehicleGeometry& g = VehicleGeometry{});

/// Pushes the events through a ZOH and steps the filter at each grid instant of the truth.
std::vector<MkfEstimate> run_filter(const SyntheticDrive& d, MixedKalmanFilter& mkf,
                                    std::vector<ZohFrame>* frames = nullptr);

/// RMS error of one estimate component over [t0_s, end).
struct Rmse {
  double vx{0.0}, vy{0.0}, r{0.0}, ax{0.0}, ay{0.0};
};
Rmse rmse(const SyntheticDrive& d, const std::vector<MkfEstimate>& e, double t0_s);

}  // namespace velest::estimation::test
