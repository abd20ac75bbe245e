#include "velest/sim/vehicle.hpp"

#include <algorithm>
#include <cmath>

#include "velest/sim/tyre.hpp"

namespace velest::sim {
namespace {

double clampd(double v, double lo, double hi) { return std::min(hi, std::max(lo, v)); }
double sign(double v) { return v > 0.0 ? 1.0 : (v < 0.0 ? -1.0 : 0.0); }

}  // namespace

std::array<double, kWheels> ackermann_angles(const CarParams& car, double steer_rad) {
  std::array<double, kWheels> d{};
  if (std::abs(steer_rad) < 1e-9) {
    return d;
  }
  // Full Ackermann: both front wheels point at one turn centre on the rear axle line.
  const double L = car.wheelbase_m();
  const double half_track = 0.5 * car.track_m();
  const double R = L / std::tan(steer_rad);  // signed turn radius of the axle midpoint
  const double left = std::atan(L / (R - half_track));
  const double right = std::atan(L / (R + half_track));
  const double a = car.steering.ackermann;
  d[kFL] = (1.0 - a) * steer_rad + a * left;
  d[kFR] = (1.0 - a) * steer_rad + a * right;
  return d;
}

Vehicle::Vehicle(const CarParams& car, const Surface& surface, double ambient_C, std::uint64_t seed)
    : car_(car), surface_(surface), ambient_C_(ambient_C), rng_(seed) {
  s_.tyre_temp_C.fill(ambient_C);
}

void Vehicle::set_pose(double x_m, double y_m, double psi_rad) {
  s_.x_m = x_m;
  s_.y_m = y_m;
  s_.psi_rad = psi_rad;
}

void Vehicle::set_speed(double vx_m_s) {
  s_.vx_m_s = vx_m_s;
  for (std::size_t i = 0; i < kWheels; ++i) {
    s_.omega_rad_s[i] = vx_m_s / car_.wheel_radius_m[i];
  }
}

void Vehicle::update_bumps(double dt_s) {
  if (surface_.bump_load_rms <= 0.0) {
    return;
  }
  // First-order (Ornstein-Uhlenbeck) load disturbance per wheel whose bandwidth
  // scales with speed (the road passes faster), RMS bump_load_rms.
  const double speed_factor = std::clamp(std::abs(s_.vx_m_s) / 10.0, 0.0, 2.0);
  const double w = 2.0 * 3.141592653589793 * surface_.bump_bandwidth_hz * std::max(0.05, speed_factor);
  const double a = std::exp(-w * dt_s);
  const double q = surface_.bump_load_rms * std::sqrt(1.0 - a * a) * std::min(1.0, speed_factor * 2.0);
  for (auto& b : bump_) {
    b = a * b + q * rng_.normal();
  }
}

void Vehicle::step(const VehicleInput& in, double dt_s) {
  const CarParams& c = car_;
  const double m = c.mass_kg;
  const double g = kGravity_m_s2;
  update_bumps(dt_s);

  // --- actuators: steering (first-order position loop, rate-limited) ---
  const double steer_cmd = clampd(in.steer_cmd_rad, -c.steering.max_angle_rad, c.steering.max_angle_rad);
  const double steer_rate = clampd((steer_cmd - s_.steer_rad) / c.steering.time_constant_s, -c.steering.max_rate_rad_s,
                                   c.steering.max_rate_rad_s);
  out_.steer_rad = ackermann_angles(c, s_.steer_rad);

  // --- motors: torque, speed and power limits, first-order response ---
  std::array<double, kWheels> motor_target{};
  double power_demand = 0.0;
  for (std::size_t i = 0; i < kWheels; ++i) {
    const double w_motor = s_.omega_rad_s[i] * c.gear_ratio;
    double t = clampd(in.motor_torque_cmd_Nm[i], -c.motor.peak_torque_Nm, c.motor.peak_torque_Nm);
    // field weakening: torque fades to zero over the last 10 % of the speed range
    const double fade =
        clampd((c.motor.max_speed_rad_s - std::abs(w_motor)) / (0.1 * c.motor.max_speed_rad_s), 0.0, 1.0);
    if (t * w_motor > 0.0) {
      t *= fade;
    }
    if (std::abs(t * w_motor) > c.motor.peak_power_W) {
      t = sign(t) * c.motor.peak_power_W / std::abs(w_motor);
    }
    motor_target[i] = t;
    power_demand += std::max(0.0, t * w_motor);
  }
  if (power_demand > c.motor.total_power_W) {
    const double k = c.motor.total_power_W / power_demand;
    for (std::size_t i = 0; i < kWheels; ++i) {
      if (motor_target[i] * s_.omega_rad_s[i] > 0.0) {
        motor_target[i] *= k;
      }
    }
  }
  const double motor_a = dt_s / (c.motor.torque_time_constant_s + dt_s);
  const double brake_a = dt_s / (c.brake.time_constant_s + dt_s);

  // --- aerodynamics and loads ---
  const double v2 = s_.vx_m_s * s_.vx_m_s;
  const double downforce = c.downforce_N_s2_m2 * v2;
  const double drag = c.drag_N_s2_m2 * v2 * sign(s_.vx_m_s);
  const double L = c.wheelbase_m();
  const double long_transfer = m * s_.ax_lt_m_s2 * c.cog_height_m / L;           // front -> rear
  const double lat_transfer = m * s_.ay_lt_m_s2 * c.cog_height_m / c.track_m();  // left -> right
  for (std::size_t i = 0; i < kWheels; ++i) {
    const bool front = i < 2;
    const bool left = (i % 2) == 0;
    const double axle_static = m * g * (front ? c.lr_m() : c.lf_m()) / L;
    const double axle_aero = downforce * (front ? c.aero_balance_front : 1.0 - c.aero_balance_front);
    const double axle_long = front ? -long_transfer : long_transfer;
    const double roll_share = front ? c.roll_share_front : 1.0 - c.roll_share_front;
    const double lat = (left ? -1.0 : 1.0) * lat_transfer * roll_share;
    const double fz = 0.5 * (axle_static + axle_aero + axle_long) + lat;
    out_.fz_N[i] = std::max(0.0, fz * (1.0 + bump_[i]));
  }

  // --- tyres ---
  double fx_sum = -drag;
  double fy_sum = 0.0;
  double mz_sum = 0.0;
  double power = 0.0;
  std::array<double, kWheels> omega_new{};
  for (std::size_t i = 0; i < kWheels; ++i) {
    const Point2 p = c.wheel_pos[i];
    const double R = c.wheel_radius_m[i];
    const double vwx = s_.vx_m_s - s_.r_rad_s * p.y_m;
    const double vwy = s_.vy_m_s + s_.r_rad_s * p.x_m;
    const double d = out_.steer_rad[i];
    const double cd = std::cos(d);
    const double sd = std::sin(d);
    const double v_long = vwx * cd + vwy * sd;
    const double v_lat = -vwx * sd + vwy * cd;
    const double denom = std::max(std::abs(v_long), kSlipMinSpeed_m_s);
    const double kappa = (s_.omega_rad_s[i] * R - v_long) / denom;
    const double alpha = std::atan2(-v_lat, denom);
    const double temp_grip =
        std::max(0.5, 1.0 - c.tyre.temp_grip_loss_per_C2 * (s_.tyre_temp_C[i] - c.tyre.optimum_temp_C) *
                                (s_.tyre_temp_C[i] - c.tyre.optimum_temp_C));
    const TyreForces f =
        tyre_forces(c.tyre, out_.fz_N[i], kappa, alpha, surface_.grip_scale * temp_grip, surface_.stiffness_scale);
    const double roll =
        c.tyre.rolling_resistance * surface_.rolling_resistance_scale * out_.fz_N[i] * std::tanh(v_long / 0.5);
    const double fx = f.fx_N - roll;
    out_.kappa[i] = kappa;
    out_.alpha_rad[i] = alpha;
    out_.fx_N[i] = fx;
    out_.fy_N[i] = f.fy_N;
    const double fbx = fx * cd - f.fy_N * sd;
    const double fby = fx * sd + f.fy_N * cd;
    fx_sum += fbx;
    fy_sum += fby;
    mz_sum += p.x_m * fby - p.y_m * fbx;

    // wheel spin, linearly implicit in the slip stiffness
    const double t_drive =
        s_.motor_torque_Nm[i] * c.gear_ratio *
        (s_.motor_torque_Nm[i] * s_.omega_rad_s[i] >= 0.0 ? c.motor.efficiency : 1.0 / c.motor.efficiency);
    const double k = f.dfx_dkappa * R / denom;  // d fx / d omega
    const double inertia = c.wheel_inertia_kg_m2 + dt_s * R * k;
    double w = s_.omega_rad_s[i] + dt_s * (t_drive - R * fx) / inertia;
    const double brake_step = dt_s * s_.brake_torque_Nm[i] / inertia;
    if (std::abs(w) <= brake_step) {
      w = 0.0;
    } else {
      w -= sign(w) * brake_step;
    }
    omega_new[i] = w;
    power += s_.motor_torque_Nm[i] * s_.omega_rad_s[i] * c.gear_ratio;

    // tyre temperature: slip power heats, convection cools
    const double slip_power = std::abs(f.fx_N * (s_.omega_rad_s[i] * R - v_long)) + std::abs(f.fy_N * v_lat);
    const double cooling =
        c.tyre.cooling_W_per_C * (0.5 + 0.5 * std::abs(s_.vx_m_s) / 10.0) * (s_.tyre_temp_C[i] - ambient_C_);
    s_.tyre_temp_C[i] += dt_s * (c.tyre.heat_fraction * slip_power - cooling) / c.tyre.heat_J_per_C;
  }

  // --- body ---
  out_.ax_m_s2 = fx_sum / m;
  out_.ay_m_s2 = fy_sum / m;
  out_.r_dot_rad_s2 = mz_sum / c.yaw_inertia_kg_m2;
  out_.power_W = power;
  const double vx_dot = out_.ax_m_s2 + s_.vy_m_s * s_.r_rad_s;
  const double vy_dot = out_.ay_m_s2 - s_.vx_m_s * s_.r_rad_s;

  s_.vx_m_s += dt_s * vx_dot;
  s_.vy_m_s += dt_s * vy_dot;
  s_.r_rad_s += dt_s * out_.r_dot_rad_s2;
  const double cp = std::cos(s_.psi_rad);
  const double sp = std::sin(s_.psi_rad);
  s_.x_m += dt_s * (s_.vx_m_s * cp - s_.vy_m_s * sp);
  s_.y_m += dt_s * (s_.vx_m_s * sp + s_.vy_m_s * cp);
  s_.psi_rad += dt_s * s_.r_rad_s;
  s_.omega_rad_s = omega_new;
  for (std::size_t i = 0; i < kWheels; ++i) {
    s_.motor_torque_Nm[i] += motor_a * (motor_target[i] - s_.motor_torque_Nm[i]);
    const double bmax = i < 2 ? c.brake.max_torque_front_Nm : c.brake.max_torque_rear_Nm;
    s_.brake_torque_Nm[i] += brake_a * (clampd(in.brake_cmd_Nm[i], 0.0, bmax) - s_.brake_torque_Nm[i]);
  }
  s_.steer_rad += dt_s * steer_rate;
  const double lt_a = dt_s / (c.pitch_roll_time_constant_s + dt_s);
  s_.ax_lt_m_s2 += lt_a * (out_.ax_m_s2 - s_.ax_lt_m_s2);
  s_.ay_lt_m_s2 += lt_a * (out_.ay_m_s2 - s_.ay_lt_m_s2);
  s_.t_s += dt_s;
}

}  // namespace velest::sim
