#pragma once
/// @file
/// The driver and the car's vehicle control unit: a path follower at the grip
/// limit (speed profile from curvature and grip, pure pursuit on the velocity
/// vector plus yaw-rate feedback, which countersteers in a slide), torque
/// allocation with torque vectoring, traction control and regenerative/
/// hydraulic braking. `aggression` > 1 enters corners above the steady-state
/// limit and shifts torque rearwards: the rear axle slides (high sideslip).
/// Technique by aggression: trail braking (braking continues past turn-in on the
/// friction circle; a calm driver brakes in a straight line) and corner-exit power
/// oversteer (early throttle, the rear past its peak slip, caught by counter-steer
/// within the sideslip stability limit). tools/sim/README.md, "The driver".

#include <vector>

#include "velest/sim/track.hpp"
#include "velest/sim/vehicle.hpp"

namespace velest::sim {

/// The aggression of the dataset's high-slip drives and of the sideslip calibration.
inline constexpr double kHighSlipAggression = 1.15;

struct DriverParams {
  double aggression = 1.0;          ///< lateral-limit multiplier of the speed profile [-]
  double grip_estimate = 1.35;      ///< friction coefficient the driver plans with [-]
  double max_speed_m_s = 28.0;      ///< speed cap [m/s]
  double start_delay_s = 2.0;       ///< standstill before moving (IMU bias calibration)
  double stop_at_s = 1e9;           ///< brake to a stop so as to be at rest by this time
  double slip_target = 0.17;        ///< traction-control slip ratio target [-]
  bool launch = false;              ///< full-throttle standing start (acceleration event)
  double launch_distance_m = 75.0;  ///< full throttle for this distance, then brake to a stop
};

enum class DriverPhase : unsigned char { kStandstill, kLaunch, kDriving, kBraking, kStopped };

class Driver {
 public:
  Driver(const CarParams& car, const Track& track, const DriverParams& p);

  /// Commands for the next step (called every simulation step).
  VehicleInput control(const VehicleState& s, const VehicleOutputs& o, double dt_s);

  [[nodiscard]] DriverPhase phase() const { return phase_; }
  [[nodiscard]] double progress_m() const { return progress_m_; }
  [[nodiscard]] double lateral_error_m() const { return lat_err_m_; }
  [[nodiscard]] bool finished() const { return finished_; }
  [[nodiscard]] double speed_profile(std::size_t i) const { return v_profile_[i]; }

 private:
  void build_speed_profile();
  [[nodiscard]] double lat_capacity(double v_m_s) const;  ///< planned lateral acceleration limit
  [[nodiscard]] double entry_factor() const;              ///< corner speeds above the planned limit
  [[nodiscard]] double over_rotation() const;             ///< extra yaw asked of torque vectoring
  /// How far braking reaches into the corner, 0 (brakes in a straight line, releases
  /// before turn-in) to 1 (trail brakes on the friction circle) [-].
  [[nodiscard]] double trail_braking() const;
  /// Corner-exit power oversteer, 0 (none) to 1: throttle before the exit, rear slip past its
  /// peak (traction control lets the rear spin up), counter-steer to catch it [-].
  [[nodiscard]] double power_oversteer() const;
  /// Longitudinal acceleration available under a lateral use `use` of the grip (0..1) [-]:
  /// the friction circle for a trail braker, released by turn-in for a calm driver.
  [[nodiscard]] double brake_share(double use) const;
  void project(const VehicleState& s);

  CarParams car_;
  const Track& track_;
  DriverParams p_;
  std::vector<double> v_profile_;
  std::vector<double> kappa_;  ///< |curvature|, the largest within +-2 m [1/m]
  std::size_t idx_ = 0;
  double progress_m_ = 0.0;
  double lat_err_m_ = 0.0;
  DriverPhase phase_ = DriverPhase::kStandstill;
  bool finished_ = false;
  std::array<double, kWheels> tc_limit_{};  ///< traction-control torque limit per motor [Nm]
  double speed_int_ = 0.0;
};

}  // namespace velest::sim
