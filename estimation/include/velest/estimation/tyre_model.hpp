#pragma once
/// @file
/// The lateral tyre model of the single-track MKF (MkfModel::kSingleTrack) as plain functions, so that
/// tests can check them against the simulator's tyre and against finite differences.
///
/// Four wheels at their positions p_i from the CoG, car frame (x forward, y left). Wheel i moves at
/// v_i = [vx - r p_i.y, vy + r p_i.x]; its slip angle is a_i = delta_i - atan2(v_i.y, v_i.x) (the front
/// wheels steer by delta, the rear ones not), so that a positive slip angle gives a positive (leftward)
/// lateral force. The lateral force follows a load-sensitive Magic Formula, reduced by the friction
/// circle for the wheel's longitudinal force T_i / R_i (the inverters' torques); both are rotated into
/// the car frame. The sums give the model's lateral force (m ay) and yaw moment (I_z rdot).

#include <array>
#include <cmath>

#include "velest/estimation/mkf_config.hpp"
#include "velest/estimation/mkf_model.hpp"
#include "velest/estimation/vehicle.hpp"
#include "velest/platform/realtime.hpp"

namespace velest::estimation {

/// Peak friction coefficient at normal load fz (N): D (1 + load_sensitivity (fz - Fz0) / Fz0), at least 0.
VELEST_RT inline double peak_friction(const MkfTyreConfig& t, double fz_n) noexcept {
  const double d = t.mf_d * (1.0 + t.load_sensitivity * (fz_n - t.nominal_load_n) / t.nominal_load_n);
  return std::fmax(d, 0.0);
}

/// Pure lateral force (N) of a tyre at slip angle alpha (rad) and normal load fz (N).
VELEST_RT inline double lateral_force(const MkfTyreConfig& t, double alpha_rad, double fz_n) noexcept {
  const double bx = t.mf_b * alpha_rad;
  const double shape = std::sin(t.mf_c * std::atan(bx - t.mf_e * (bx - std::atan(bx))));
  return peak_friction(t, fz_n) * fz_n * shape;
}

/// The tyre maps on a surface of grip g relative to the car file's: D g, B sqrt(g) (MkfTyreConfig::grip_init).
VELEST_RT inline MkfTyreConfig tyre_on_surface(const MkfTyreConfig& t, double grip) noexcept {
  MkfTyreConfig s = t;
  s.mf_d = t.mf_d * grip;
  s.mf_b = t.mf_b * std::sqrt(grip);
  return s;
}
/// The SR map of the single-track model: the paper filter's map with the tyre's longitudinal Magic Formula.
VELEST_RT inline SlipMapConfig single_track_slip_map(const MkfConfig& c) noexcept {
  SlipMapConfig s = c.slip;
  s.mf_b = c.tyre.long_mf_b;
  s.mf_c = c.tyre.long_mf_c;
  s.mf_d = c.tyre.long_mf_d;
  return s;
}
VELEST_RT inline SlipMapConfig slip_map_on_surface(const SlipMapConfig& c, double grip) noexcept {
  SlipMapConfig s = c;
  s.mf_d = c.mf_d * grip;
  s.mf_b = c.mf_b * std::sqrt(grip);
  return s;
}

/// What the tyres of the model exert on the car at a state.
struct TyreBalance {
  double fy_n{0.0};    ///< sum of the lateral (car-frame y) forces (N): the model of m ay
  double mz_nm{0.0};   ///< yaw moment about the CoG (N m): the model of I_z rdot
  double peak_n{0.0};  ///< sum of the wheels' friction limits mu D(Fz) Fz (N)
};

/// The tyres' car-frame lateral force and yaw moment at (vx, vy, r) with front road-wheel angle delta,
/// wheel torques (N m, wheel side; 0 for an unknown one) and normal loads (N).
VELEST_RT inline TyreBalance tyre_balance(const MkfTyreConfig& t, const VehicleGeometry& g, double vx_m_s,
                                          double vy_m_s, double r_rad_s, double delta_rad,
                                          const std::array<double, kNumWheels>& torque_nm,
                                          const std::array<double, kNumWheels>& fz_n) noexcept {
  TyreBalance b;
  const double cd = std::cos(delta_rad);
  const double sd = std::sin(delta_rad);
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    const Vec2& p = g.wheel_m[i];
    const double u = vx_m_s - r_rad_s * p.y;
    const double w = vy_m_s + r_rad_s * p.x;
    const bool front = is_front(i);
    const double alpha = (front ? delta_rad : 0.0) - std::atan2(w, u);
    const double limit = peak_friction(t, fz_n[i]) * fz_n[i];
    b.peak_n += limit;
    double fx = torque_nm[i] / g.wheel_radius_m[i];
    double fy = lateral_force(t, alpha, fz_n[i]);
    // Friction circle: the longitudinal force uses part of the grip.
    if (!(std::fabs(fx) < limit)) {
      fx = std::copysign(limit, fx);
      fy = 0.0;
    } else if (limit > 0.0) {
      const double q = fx / limit;
      fy *= std::sqrt(1.0 - q * q);
    }
    const double c = front ? cd : 1.0;
    const double s = front ? sd : 0.0;
    const double fbx = fx * c - fy * s;
    const double fby = fx * s + fy * c;
    b.fy_n += fby;
    b.mz_nm += p.x * fby - p.y * fbx;
  }
  return b;
}

}  // namespace velest::estimation
