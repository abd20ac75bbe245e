#pragma once
/// @file
/// The simulator's true car: every physical parameter of the simulated
/// Formula Student car, with its unit and where the number comes from.
/// This is the single place where the true car is described; the rest of
/// velest_sim reads it from here.
///
/// Sources:
///  [paper]  Srinivasan et al., RA-L 2020 (AMZ "pilatus", 2019): 0-100 km/h 2.1 s,
///           1.7 g lateral, ~10 deg rear-axle sideslip, ~20 % launch slip.
///  [amz17]  AMZ's public FS simulator configuration of "gotthard" (2017), MIT licence,
///           as quoted in shared/notes/fs-car-facts.md.
///  [config] app/config/fs-car.toml [vehicle]: the ECU's view of the geometry. The
///           geometry here must equal it exactly (test/sim/car_config_test.cpp checks).
///  [fsrules] Formula Student rules: 80 kW accumulator power limit, track layout limits.
///  [amk]    AMK DD5-14-10-POW hub motors as used by AMZ: 21 Nm peak, 20000 rpm.
///  [calib]  chosen here so that the calibration tests (test/sim/calibration_test.cpp)
///           reproduce the [paper] figures.
///
/// Frame: origin at the centre of gravity (CoG), x forward, y left, z up; angles
/// positive counter-clockwise. Wheel order everywhere: FL, FR, RL, RR.

#include <array>
#include <cstddef>

namespace velest::sim {

inline constexpr std::size_t kWheels = 4;  ///< FL, FR, RL, RR
enum Wheel : std::size_t { kFL = 0, kFR = 1, kRL = 2, kRR = 3 };

/// A point in the body frame, from the CoG [m].
struct Point2 {
  double x_m;
  double y_m;
};

/// Pacejka Magic Formula coefficients, y = D sin(C atan(B x - E (B x - atan(B x)))),
/// with D the friction coefficient at the nominal load, scaled by load sensitivity.
struct MagicFormula {
  double B;  ///< stiffness factor [-]
  double C;  ///< shape factor [-]
  double D;  ///< peak friction coefficient at nominal load [-]
  double E;  ///< curvature factor [-]
};

struct TyreParams {
  MagicFormula lateral;       ///< pure lateral slip, x = slip angle [rad]
  MagicFormula longitudinal;  ///< pure longitudinal slip, x = slip ratio [-]
  double nominal_load_N;      ///< Fz0 of the load sensitivity [N]
  double load_sensitivity;    ///< dD/D per dFz/Fz0 [-] (negative: grip falls with load)
  /// Combined slip weighting (Pacejka 2002 form): Fx *= cos(Cxa atan(Bxa alpha)),
  /// Fy *= cos(Cyk atan(Byk kappa)).
  double Bxa, Cxa, Byk, Cyk;
  double rolling_resistance;     ///< rolling resistance coefficient [-]
  double optimum_temp_C;         ///< tyre temperature of peak grip [degC]
  double temp_grip_loss_per_C2;  ///< grip factor 1 - k (T - T_opt)^2 [1/degC^2]
  double heat_J_per_C;           ///< tyre heat capacity (surface layer) [J/degC]
  double cooling_W_per_C;        ///< convective cooling at 10 m/s [W/degC]
  double heat_fraction;          ///< share of the slip power that heats the tyre [-]
};

struct MotorParams {
  double peak_torque_Nm;          ///< at the motor shaft [Nm] [amk]
  double max_speed_rad_s;         ///< motor shaft [rad/s] (20000 rpm) [amk]
  double peak_power_W;            ///< per motor [W] [amk]
  double total_power_W;           ///< all four motors together [W] [fsrules]
  double torque_time_constant_s;  ///< first-order torque response [s] [calib]
  double efficiency;              ///< gearbox efficiency [-]
};

struct BrakeParams {
  double max_torque_front_Nm;  ///< hydraulic brake torque per front wheel [Nm]
  double max_torque_rear_Nm;   ///< per rear wheel [Nm]
  double time_constant_s;      ///< hydraulic pressure build-up [s]
};

struct SteeringParams {
  double max_angle_rad;    ///< mean road-wheel angle limit [rad]
  double max_rate_rad_s;   ///< actuator rate limit at the road wheels [rad/s]
  double time_constant_s;  ///< actuator position loop [s]
  double ackermann;        ///< 1 = full Ackermann, 0 = parallel steer [-]
};

struct CarParams {
  // --- mass and inertia [amz17] ---
  double mass_kg;                     ///< driverless car, no driver [kg]
  double yaw_inertia_kg_m2;           ///< I_z [kg m^2]
  double cog_height_m;                ///< h_cg [m]
  double roll_share_front;            ///< share of lateral load transfer on the front axle [-]
  double pitch_roll_time_constant_s;  ///< load transfer lags the accelerations [s]
  // --- geometry [config] ---
  std::array<Point2, kWheels> wheel_pos;             ///< wheel centres from the CoG [m]
  std::array<double, kWheels> wheel_radius_m;        ///< dynamic rolling radius [m]
  double gear_ratio;                                 ///< motor revolutions per wheel revolution [-]
  Point2 imu1_pos, imu2_pos, optical_pos, gnss_pos;  ///< sensor mounting points [m]
  // --- wheels and drivetrain ---
  double wheel_inertia_kg_m2;  ///< wheel + reflected drivetrain, per wheel [kg m^2] [amz17]
  MotorParams motor;
  BrakeParams brake;
  SteeringParams steering;
  TyreParams tyre;
  // --- aerodynamics [amz17] ---
  double downforce_N_s2_m2;   ///< F_z = c v^2 [N s^2/m^2]
  double drag_N_s2_m2;        ///< F_x = -c v^2 [N s^2/m^2]
  double aero_balance_front;  ///< share of downforce on the front axle [-]

  [[nodiscard]] constexpr double lf_m() const { return wheel_pos[kFL].x_m; }
  [[nodiscard]] constexpr double lr_m() const { return -wheel_pos[kRL].x_m; }
  [[nodiscard]] constexpr double wheelbase_m() const { return lf_m() + lr_m(); }
  [[nodiscard]] constexpr double track_m() const { return wheel_pos[kFL].y_m - wheel_pos[kFR].y_m; }
};

/// The reference car. Geometry equals app/config/fs-car.toml [vehicle].
inline constexpr CarParams kDefaultCar{
    .mass_kg = 190.0,                    // [amz17]
    .yaw_inertia_kg_m2 = 110.0,          // [amz17]
    .cog_height_m = 0.262,               // [amz17]
    .roll_share_front = 0.5,             // [calib] balanced anti-roll bars
    .pitch_roll_time_constant_s = 0.05,  // [calib] ~3 Hz chassis pitch/roll mode
    .wheel_pos = {Point2{0.765, 0.6}, Point2{0.765, -0.6}, Point2{-0.765, 0.6}, Point2{-0.765, -0.6}},  // [config]
    .wheel_radius_m = {0.231, 0.231, 0.231, 0.231},  // [config] = [amz17] dynamic radius
    .gear_ratio = 14.0,                              // [config]
    .imu1_pos = {0.10, 0.05},                        // [config]
    .imu2_pos = {-0.35, -0.10},                      // [config]
    .optical_pos = {1.10, 0.0},                      // [config]
    .gnss_pos = {-0.20, 0.0},                        // [config]
    .wheel_inertia_kg_m2 = 0.4,                      // [amz17], as given per wheel
    .motor = {.peak_torque_Nm = 21.0,                // [amk]
              .max_speed_rad_s = 2094.4,             // [amk] 20000 rpm
              .peak_power_W = 35000.0,               // [amk]
              .total_power_W = 80000.0,              // [fsrules]
              .torque_time_constant_s = 0.008,       // [calib] inverter current loop + CAN command
              .efficiency = 0.95},                   // [calib] single-stage planetary
    .brake = {.max_torque_front_Nm = 650.0, .max_torque_rear_Nm = 450.0, .time_constant_s = 0.04},  // [calib]
    .steering = {.max_angle_rad = 0.40,                                   // [calib] ~23 deg at the road wheels
                 .max_rate_rad_s = 1.2,                                   // [calib] driverless steering actuator
                 .time_constant_s = 0.03,                                 // [calib]
                 .ackermann = 0.6},                                       // [calib]
    .tyre = {.lateral = {.B = 12.56, .C = 1.38, .D = 1.60, .E = -0.58},   // [amz17]
             .longitudinal = {.B = 9.0, .C = 1.65, .D = 1.55, .E = 0.0},  // [calib] peak near 15 % slip
             .nominal_load_N = 500.0,                                     // [calib] static load ~466 N
             .load_sensitivity = -0.25,                                   // [calib] 1.7 g with downforce
             .Bxa = 8.0,
             .Cxa = 1.1,
             .Byk = 6.0,
             .Cyk = 1.1,                     // [calib] Pacejka 2002 combined-slip weights
             .rolling_resistance = 0.015,    // [calib]
             .optimum_temp_C = 55.0,         // [calib] racing slick window 45-65 degC
             .temp_grip_loss_per_C2 = 4e-5,  // [calib] -6.4 % grip at 15 degC
             .heat_J_per_C = 2500.0,
             .cooling_W_per_C = 15.0,
             .heat_fraction = 1.0},
    .downforce_N_s2_m2 = 1.90,   // [amz17] 1.22 * 2.6 * 0.6
    .drag_N_s2_m2 = 0.70,        // [amz17]
    .aero_balance_front = 0.45,  // [calib]
};

inline constexpr double kGravity_m_s2 = 9.81;

}  // namespace velest::sim
