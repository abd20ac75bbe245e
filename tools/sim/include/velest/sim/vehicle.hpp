#pragma once
/// @file
/// The four-wheel vehicle model: planar rigid body (vx, vy, yaw rate) in the
/// body frame at the CoG, the spin of each wheel, Magic Formula tyres with
/// combined slip, quasi-static longitudinal and lateral load transfer,
/// aerodynamic drag and downforce, four motors with torque/power/speed limits and
/// a first-order torque response, hydraulic brakes, Ackermann steering through a
/// rate-limited actuator, and tyre temperatures.
///
/// Integration: fixed step (1 ms by default), semi-implicit Euler for the body,
/// linearly implicit (backward Euler on the tyre slip stiffness) for the wheel
/// spin, which is the stiff part at low speed.

#include <array>
#include <cstdint>

#include "velest/sim/car.hpp"
#include "velest/sim/rng.hpp"
#include "velest/sim/surface.hpp"

namespace velest::sim {

/// Slip quantities are regularised below this wheel speed [m/s]:
/// kappa = (omega R - v_x,w) / max(|v_x,w|, kSlipMinSpeed_m_s), likewise alpha.
inline constexpr double kSlipMinSpeed_m_s = 1.0;

struct VehicleInput {
  double steer_cmd_rad = 0.0;                         ///< mean road-wheel angle command
  std::array<double, kWheels> motor_torque_cmd_Nm{};  ///< at the motor shaft
  std::array<double, kWheels> brake_cmd_Nm{};         ///< hydraulic brake torque request, >= 0
};

struct VehicleState {
  double t_s = 0.0;
  double x_m = 0.0, y_m = 0.0, psi_rad = 0.0;        ///< pose in the world frame
  double vx_m_s = 0.0, vy_m_s = 0.0, r_rad_s = 0.0;  ///< body frame at the CoG
  std::array<double, kWheels> omega_rad_s{};         ///< wheel spin
  std::array<double, kWheels> motor_torque_Nm{};     ///< actual motor shaft torque
  std::array<double, kWheels> brake_torque_Nm{};     ///< actual hydraulic brake torque
  std::array<double, kWheels> tyre_temp_C{};
  double steer_rad = 0.0;   ///< actual mean road-wheel angle
  double ax_lt_m_s2 = 0.0;  ///< accelerations that drive the load transfer (lagged)
  double ay_lt_m_s2 = 0.0;
};

/// Quantities derived in a step (valid for the state at the start of the step).
struct VehicleOutputs {
  double ax_m_s2 = 0.0;  ///< body-frame acceleration at the CoG: dvx/dt - vy r
  double ay_m_s2 = 0.0;  ///< dvy/dt + vx r
  double r_dot_rad_s2 = 0.0;
  std::array<double, kWheels> fz_N{};
  std::array<double, kWheels> kappa{};      ///< slip ratio (regularised, see kSlipMinSpeed_m_s)
  std::array<double, kWheels> alpha_rad{};  ///< slip angle
  std::array<double, kWheels> steer_rad{};  ///< per-wheel steering angle (Ackermann)
  std::array<double, kWheels> fx_N{};       ///< tyre forces, wheel frame
  std::array<double, kWheels> fy_N{};
  double power_W = 0.0;  ///< electrical drive power (positive: traction)
};

class Vehicle {
 public:
  Vehicle(const CarParams& car, const Surface& surface, double ambient_C, std::uint64_t seed);

  /// Advances by dt_s with the given commands.
  void step(const VehicleInput& in, double dt_s);

  [[nodiscard]] const VehicleState& state() const { return s_; }
  [[nodiscard]] const VehicleOutputs& outputs() const { return out_; }
  [[nodiscard]] const CarParams& car() const { return car_; }
  [[nodiscard]] const Surface& surface() const { return surface_; }
  /// Places the car (at rest unless speeds are given), e.g. at the start of a track.
  void set_pose(double x_m, double y_m, double psi_rad);
  void set_speed(double vx_m_s);
  /// Every tyre at this temperature (default: the ambient's).
  void set_tyre_temp(double temp_C) { s_.tyre_temp_C.fill(temp_C); }

 private:
  void update_bumps(double dt_s);
  CarParams car_;
  Surface surface_;
  double ambient_C_;
  Rng rng_;
  VehicleState s_;
  VehicleOutputs out_;
  std::array<double, kWheels> bump_{};  ///< relative vertical load disturbance per wheel
};

/// Per-wheel steering angles from the mean road-wheel angle (front only, Ackermann share).
std::array<double, kWheels> ackermann_angles(const CarParams& car, double steer_rad);

}  // namespace velest::sim
