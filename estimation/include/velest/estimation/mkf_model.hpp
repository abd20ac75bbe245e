#pragma once
/// @file
/// The Mixed Kalman Filter's models as plain functions, so that tests can
/// check them against finite differences and independent computations.
///
/// State x = [vx, vy, r, ax, ay, g] (m/s, m/s, rad/s, m/s^2, m/s^2, 1) at the CoG,
/// car frame: the five estimates the filter sends and, for MkfModel::kSingleTrack, the surface grip g
/// relative to the car file's tyres (MkfTyreConfig::grip_init; constant 1 in the paper's filter).
/// Propagation (Euler, step dt):
///   v' = a + [vy r, -vx r],  r' = 0,  a' = 0,  g' = 0   (plus white noise).

#include <array>
#include <cmath>

#include "velest/estimation/kalman.hpp"
#include "velest/estimation/mkf_config.hpp"
#include "velest/estimation/samples.hpp"
#include "velest/platform/realtime.hpp"

namespace velest::estimation {

inline constexpr int kStateDim = 6;
/// The estimates the filter sends (vx, vy, r, ax, ay): the state's first kOutputDim entries.
inline constexpr int kOutputDim = 5;
enum StateIndex : int { kVx = 0, kVy = 1, kR = 2, kAx = 3, kAy = 4, kGrip = 5 };
using State = Vec<kStateDim>;
using Covariance = Mat<kStateDim, kStateDim>;

/// Standard gravity (m/s^2).
inline constexpr double kGravity = 9.80665;

/// One propagation step of the state.
VELEST_RT inline State propagate(const State& x, double dt) noexcept {
  State y = x;
  y(kVx) += dt * (x(kAx) + x(kVy) * x(kR));
  y(kVy) += dt * (x(kAy) - x(kVx) * x(kR));
  return y;
}

/// Jacobian of propagate() with respect to x.
VELEST_RT inline Covariance propagation_jacobian(const State& x, double dt) noexcept {
  Covariance F = Covariance::Identity();
  F(kVx, kVy) = dt * x(kR);
  F(kVx, kR) = dt * x(kVy);
  F(kVx, kAx) = dt;
  F(kVy, kVx) = -dt * x(kR);
  F(kVy, kR) = -dt * x(kVx);
  F(kVy, kAy) = dt;
  return F;
}

/// Process noise added in one step of length dt (the grip's random walk is the filter's: MkfTyreConfig::grip_walk).
VELEST_RT inline Covariance process_noise(const MkfProcessNoise& q, double dt) noexcept {
  Covariance Q = Covariance::Zero();
  Q(kVx, kVx) = q.vel_m_s2 * q.vel_m_s2 * dt;
  Q(kVy, kVy) = Q(kVx, kVx);
  Q(kR, kR) = q.yaw_acc_rad_s2 * q.yaw_acc_rad_s2 * dt;
  Q(kAx, kAx) = q.jerk_m_s3 * q.jerk_m_s3 * dt;
  Q(kAy, kAy) = Q(kAx, kAx);
  return Q;
}

/// Normal load of each wheel (N), order FL, FR, RL, RR: static load from the
/// geometry, longitudinal and lateral load transfer, downforce.
VELEST_RT inline std::array<double, kNumWheels> wheel_loads(const SlipMapConfig& c, double lf_m, double lr_m,
                                                            double track_m, double vx_m_s, double ax_m_s2,
                                                            double ay_m_s2) noexcept {
  const double wb = lf_m + lr_m;
  const double m = c.mass_kg;
  const double front_static = 0.5 * m * kGravity * lr_m / wb;
  const double rear_static = 0.5 * m * kGravity * lf_m / wb;
  const double long_transfer = 0.5 * m * ax_m_s2 * c.cog_height_m / wb;  // to the rear when accelerating
  const double lat_total = m * ay_m_s2 * c.cog_height_m / track_m;       // to the right when ay > 0
  const double lat_front = lat_total * lr_m / wb;  // per front wheel: the axles share by static load
  const double lat_rear = lat_total * lf_m / wb;
  const double aero = 0.25 * c.downforce_n_s2_m2 * vx_m_s * vx_m_s;
  std::array<double, kNumWheels> fz{
      {front_static - long_transfer - lat_front + aero, front_static - long_transfer + lat_front + aero,
       rear_static + long_transfer - lat_rear + aero, rear_static + long_transfer + lat_rear + aero}};
  for (double& f : fz) {
    f = std::fmax(f, c.min_load_n);
  }
  return fz;
}

/// f = F / (D Fz) with F = T / R: the force ratio of a wheel carrying torque T (N m) with radius R (m)
/// and normal load Fz (N), the one SR(T) inverts (odd and increasing in SR).
VELEST_RT inline double force_ratio(const SlipMapConfig& c, double torque_nm, double radius_m, double fz_n) noexcept {
  return (torque_nm / radius_m) / (c.mf_d * fz_n);
}

/// SR(T): slip ratio of a wheel carrying torque T (N m) with radius R (m) and
/// normal load Fz (N), from the inverse of F = D Fz sin(C atan(B SR)).
/// Returns NaN when |F| exceeds max_force_ratio of the peak force (grip limit).
VELEST_RT inline double slip_ratio_from_torque(const SlipMapConfig& c, double torque_nm, double radius_m,
                                               double fz_n) noexcept {
  const double f = force_ratio(c, torque_nm, radius_m, fz_n);
  if (!(std::fabs(f) <= c.max_force_ratio)) {
    return std::nan("");
  }
  return std::tan(std::asin(f) / c.mf_c) / c.mf_b;
}

/// The velocity of a wheel centre in the car frame implied by its sensors, under
/// the assumption that the wheel rolls along its heading:
///   v_i = [cos d, sin d] * omega * R / (SR + 1).
VELEST_RT inline Vec<2> wheel_velocity(double delta_rad, double omega_rad_s, double radius_m, double slip) noexcept {
  const double speed = omega_rad_s * radius_m / (slip + 1.0);
  Vec<2> v;
  v << std::cos(delta_rad) * speed, std::sin(delta_rad) * speed;
  return v;
}

/// A velocity measured at point p (from the CoG) moved to the CoG with the yaw
/// rate r: v_cog = v_p - r x p = v_p + [r py, -r px].
VELEST_RT inline Vec<2> move_to_cog(const Vec<2>& v_p, double r, const Vec2& p) noexcept {
  Vec<2> v;
  v << v_p(0) + r * p.y, v_p(1) - r * p.x;
  return v;
}

/// Specific force seen by an accelerometer at point p for CoG acceleration a,
/// yaw rate r and yaw acceleration rdot (planar rigid body):
///   a_p = a + rdot x p + r x (r x p) = a + [-rdot py - r^2 px, rdot px - r^2 py].
VELEST_RT inline Vec<2> accel_at_point(double ax, double ay, double r, double rdot, const Vec2& p) noexcept {
  Vec<2> a;
  a << ax - rdot * p.y - r * r * p.x, ay + rdot * p.x - r * r * p.y;
  return a;
}

}  // namespace velest::estimation
