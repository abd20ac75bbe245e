#include "velest/sim/driver.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace velest::sim {
Driver::Driver(const CarParams& car, const Track& track, const DriverParams& p) : car_(car), track_(track), p_(p) {
  tc_limit_.fill(car_.motor.peak_torque_Nm);
  build_speed_profile();
}

double Driver::entry_factor() const { return 1.0 + 0.5 * (p_.aggression - 1.0); }
double Driver::over_rotation() const { return std::max(0.0, 2.0 * (p_.aggression - 1.0)); }
double Driver::trail_braking() const { return std::clamp((p_.aggression - 0.9) / 0.3, 0.0, 1.0); }
double Driver::power_oversteer() const { return std::clamp((p_.aggression - 1.0) / 0.2, 0.0, 1.0); }

double Driver::brake_share(double use) const {
  const double u = std::clamp(use, 0.0, 1.0);
  const double circle = std::sqrt(1.0 - u * u);
  const double straight = std::max(0.0, 1.0 - u / 0.2);  // off the brake by a fifth of the grip
  const double t = trail_braking();
  return t * circle + (1.0 - t) * straight;
}

double Driver::lat_capacity(double v) const {
  const double fz = (car_.mass_kg * kGravity_m_s2 + car_.downforce_N_s2_m2 * v * v) / 4.0;
  const double ls = 1.0 + car_.tyre.load_sensitivity * (fz - car_.tyre.nominal_load_N) / car_.tyre.nominal_load_N;
  return entry_factor() * p_.grip_estimate * ls * 4.0 * fz / car_.mass_kg;
}

void Driver::build_speed_profile() {
  const std::size_t n = track_.size();
  const double ds = track_.ds_m();
  const double m = car_.mass_kg;
  const double g = kGravity_m_s2;
  v_profile_.assign(n, p_.max_speed_m_s);
  const auto window = static_cast<std::ptrdiff_t>(std::lround(2.0 / ds));
  kappa_.assign(n, 0.0);
  std::vector<double>& kappa = kappa_;
  for (std::size_t i = 0; i < n; ++i) {
    double k = 0.0;
    for (std::ptrdiff_t d = -window; d <= window; ++d) {
      const std::ptrdiff_t j = static_cast<std::ptrdiff_t>(i) + d;
      const auto ns = static_cast<std::ptrdiff_t>(n);
      const std::ptrdiff_t jj = track_.closed() ? ((j % ns) + ns) % ns : std::clamp<std::ptrdiff_t>(j, 0, ns - 1);
      k = std::max(k, std::abs(track_.curvature(static_cast<std::size_t>(jj))));
    }
    kappa[i] = k;
    // hairpins: the steering the corner's geometry takes leaves less than the front slip
    // angle of the grip limit (about 0.12 rad): plan less grip there, so that the car is
    // slow and turns on lock instead of pushing wide with the steering at its stop
    const double room = car_.steering.max_angle_rad - std::atan(car_.wheelbase_m() * k);
    const double steer_room = std::clamp(room / 0.12, 0.5, 1.0);
    // largest v with v^2 k <= mu_eff(v) (g + c v^2 / m): bisection (mu_eff falls with load)
    double lo = 0.0;
    double hi = p_.max_speed_m_s;
    for (int it = 0; it < 40; ++it) {
      const double v = 0.5 * (lo + hi);
      if (v * v * k <= steer_room * lat_capacity(v)) {
        lo = v;
      } else {
        hi = v;
      }
    }
    v_profile_[i] = lo;
  }
  // friction-circle-limited acceleration and braking passes
  auto lat_use = [&](std::size_t i, double v) { return std::min(1.0, v * v * kappa[i] / lat_capacity(v)); };
  auto long_avail = [&](std::size_t i, double v, double a_max) {
    const double use = lat_use(i, v);
    return a_max * std::sqrt(std::max(0.05, 1.0 - use * use));
  };
  // braking: on the friction circle for a trail braker; a calm driver's braking ends
  // where the corner begins, so the profile reaches the corner speed before turn-in
  auto brake_avail = [&](std::size_t i, double v, double a_max) {
    return a_max * std::max(0.05, brake_share(lat_use(i, v)));
  };
  const double a_brake = 0.85 * p_.grip_estimate * g;
  const double a_drive = 0.8 * p_.grip_estimate * g;
  const int passes = track_.closed() ? 3 : 1;
  if (!track_.closed()) {
    v_profile_.front() = 0.0;
    v_profile_.back() = 0.0;
  }
  for (int pass = 0; pass < passes; ++pass) {
    for (std::size_t k = 1; k <= n; ++k) {  // backward (braking)
      const std::size_t i = (n - k);
      const std::size_t j = i + 1 < n ? i + 1 : (track_.closed() ? 0 : i);
      if (j == i) {
        continue;
      }
      const double vj = v_profile_[j];
      v_profile_[i] = std::min(v_profile_[i], std::sqrt(vj * vj + 2.0 * brake_avail(j, vj, a_brake) * ds));
    }
    for (std::size_t i = 0; i < n; ++i) {  // forward (traction and power)
      const std::size_t j = i + 1 < n ? i + 1 : (track_.closed() ? 0 : i);
      if (j == i) {
        continue;
      }
      const double vi = v_profile_[i];
      const double a_pow = car_.motor.total_power_W / (m * std::max(vi, 1.0));
      v_profile_[j] =
          std::min(v_profile_[j], std::sqrt(vi * vi + 2.0 * std::min(long_avail(i, vi, a_drive), a_pow) * ds));
    }
  }
  if (!track_.closed()) {
    // let the car start: a standing start profile should not pin the first sample to 0
    v_profile_.front() = v_profile_[std::min<std::size_t>(n - 1, 4)];
  }
}

void Driver::project(const VehicleState& s) {
  const std::size_t n = track_.size();
  auto dist2 = [&](std::size_t i) {
    const double dx = s.x_m - track_.x(i);
    const double dy = s.y_m - track_.y(i);
    return dx * dx + dy * dy;
  };
  std::size_t best = idx_;
  double best_d = dist2(idx_);
  const auto lo = static_cast<std::ptrdiff_t>(-20);
  const auto hi = static_cast<std::ptrdiff_t>(80);
  for (std::ptrdiff_t d = lo; d <= hi; ++d) {
    std::ptrdiff_t j = static_cast<std::ptrdiff_t>(idx_) + d;
    const auto ns = static_cast<std::ptrdiff_t>(n);
    if (track_.closed()) {
      j = ((j % ns) + ns) % ns;
    } else if (j < 0 || j >= ns) {
      continue;
    }
    const auto ju = static_cast<std::size_t>(j);
    const double dd = dist2(ju);
    if (dd < best_d) {
      best_d = dd;
      best = ju;
    }
  }
  std::ptrdiff_t step = static_cast<std::ptrdiff_t>(best) - static_cast<std::ptrdiff_t>(idx_);
  if (track_.closed()) {
    const auto ns = static_cast<std::ptrdiff_t>(n);
    if (step > ns / 2) {
      step -= ns;
    } else if (step < -ns / 2) {
      step += ns;
    }
  }
  progress_m_ += static_cast<double>(step) * track_.ds_m();
  idx_ = best;
  const double h = track_.heading(idx_);
  lat_err_m_ = -std::sin(h) * (s.x_m - track_.x(idx_)) + std::cos(h) * (s.y_m - track_.y(idx_));
}

VehicleInput Driver::control(const VehicleState& s, const VehicleOutputs& o, double dt_s) {
  VehicleInput in{};
  project(s);
  const CarParams& c = car_;
  const double v = std::hypot(s.vx_m_s, s.vy_m_s);
  const double m = c.mass_kg;
  const double R = c.wheel_radius_m[kFL];

  // --- phase ---
  const double stop_time = std::max(s.vx_m_s, 0.0) / (0.6 * p_.grip_estimate * kGravity_m_s2) + 1.0;
  if (phase_ == DriverPhase::kStandstill && s.t_s >= p_.start_delay_s) {
    phase_ = p_.launch ? DriverPhase::kLaunch : DriverPhase::kDriving;
    // launch control: start from the torque the static load can transmit
    // with the load transfer of the expected acceleration
    const double a_exp = 0.85 * p_.grip_estimate * kGravity_m_s2;
    const double transfer = 0.5 * c.mass_kg * a_exp * c.cog_height_m / c.wheelbase_m();
    for (std::size_t i = 0; i < kWheels; ++i) {
      const double fz = 0.25 * c.mass_kg * kGravity_m_s2 + (i < 2 ? -transfer : transfer);
      tc_limit_[i] = std::min(c.motor.peak_torque_Nm, p_.grip_estimate * fz * R / c.gear_ratio);
    }
  }
  if ((phase_ == DriverPhase::kDriving || phase_ == DriverPhase::kLaunch) && s.t_s >= p_.stop_at_s - stop_time) {
    phase_ = DriverPhase::kBraking;
  }
  const bool near_end = !track_.closed() && progress_m_ > track_.length_m() - 8.0;
  if (phase_ == DriverPhase::kLaunch && progress_m_ >= p_.launch_distance_m) {
    phase_ = DriverPhase::kBraking;
  }
  if ((phase_ == DriverPhase::kBraking || near_end) && s.vx_m_s < 0.3 && s.t_s > p_.start_delay_s + 0.5) {
    phase_ = DriverPhase::kStopped;
    finished_ = true;
  }
  if (phase_ == DriverPhase::kStandstill || phase_ == DriverPhase::kStopped) {
    in.brake_cmd_Nm = {150.0, 150.0, 100.0, 100.0};
    in.steer_cmd_rad = s.steer_rad;
    return in;
  }

  // the track sample `metres` ahead of the car's (wrapped on a closed track, clamped on an open one)
  auto index_ahead = [&](double metres) {
    const auto k = static_cast<std::size_t>(std::lround(std::max(0.0, metres) / track_.ds_m()));
    return track_.closed() ? (idx_ + k) % track_.size() : std::min(track_.size() - 1, idx_ + k);
  };

  // --- lateral: pure pursuit on the velocity vector, yaw-rate feedback ---
  const double look = std::clamp(2.5 + 0.28 * v, 3.0, 10.0);
  const std::size_t ti = index_ahead(look);
  const double dx = track_.x(ti) - s.x_m;
  const double dy = track_.y(ti) - s.y_m;
  const double beta = v > 1.0 ? std::atan2(s.vy_m_s, s.vx_m_s) : 0.0;
  const double course = s.psi_rad + beta;
  const double eta = wrap_angle(std::atan2(dy, dx) - course);
  const double ld = std::max(1.0, std::hypot(dx, dy));
  const double kappa_cmd = 2.0 * std::sin(eta) / ld;
  const double r_des = s.vx_m_s * kappa_cmd;
  const double L = c.wheelbase_m();
  const double k_r = 0.12;
  // steer so that the front axle points along the commanded path; in a slide the
  // body sideslip is added back (countersteer) and the yaw-rate error damps. A
  // driver who provokes power oversteer counter-steers by more of the sideslip.
  const double po = power_oversteer();
  const double k_beta = 0.6 + 0.4 * po;
  const double steer = std::atan(L * kappa_cmd) + k_beta * beta + k_r * (r_des - s.r_rad_s);
  in.steer_cmd_rad = std::clamp(steer, -c.steering.max_angle_rad, c.steering.max_angle_rad);

  // --- longitudinal: speed profile ---
  // corner exit: in a corner whose curvature falls over the next 3 m
  const bool exiting = kappa_[idx_] > 1.0 / 40.0 && kappa_[index_ahead(3.0)] < 0.9 * kappa_[idx_];
  double v_ref = 0.0;
  if (phase_ == DriverPhase::kLaunch) {
    v_ref = p_.max_speed_m_s + 10.0;
  } else if (phase_ == DriverPhase::kDriving) {
    // on the exit, an aggressive driver looks further ahead and is on the power earlier
    const double early = exiting ? po : 0.0;
    const std::size_t ai = index_ahead(0.25 * v + 4.0 * early);
    v_ref = std::min(v_profile_[ai], v_profile_[idx_] + 0.5 + 1.5 * early);
  }
  const double err = v_ref - s.vx_m_s;
  speed_int_ = std::clamp(speed_int_ + dt_s * err, -2.0, 2.0);
  double a_cmd = 3.0 * err + 0.5 * speed_int_;
  // on full lock the front axle has nothing left: the driver lifts instead of pushing wide
  const bool on_lock = std::abs(steer) >= c.steering.max_angle_rad;
  if (phase_ == DriverPhase::kDriving && on_lock) {
    a_cmd = std::min(a_cmd, 0.0);
  }
  if (phase_ == DriverPhase::kDriving && exiting && !on_lock && s.vx_m_s < v_ref + 1.0) {
    // power on the exit before the speed profile asks for it: the rear, with most of the
    // torque, goes past its peak slip and the stability limit below bounds the slide
    a_cmd = std::max(a_cmd, po * 0.5 * p_.grip_estimate * kGravity_m_s2);
  }
  if (phase_ == DriverPhase::kBraking) {
    a_cmd = -0.6 * p_.grip_estimate * kGravity_m_s2;
  }
  const double drag = c.drag_N_s2_m2 * s.vx_m_s * s.vx_m_s;
  double f_cmd = m * a_cmd + drag;
  if (phase_ == DriverPhase::kDriving && f_cmd < 0.0) {
    // braking shares the grip with the cornering the car does now: a trail braker
    // tapers it on the friction circle, a calm driver is off the brake by turn-in
    const double use_now = std::abs(s.vx_m_s * s.r_rad_s) / lat_capacity(v);
    f_cmd = std::max(f_cmd, -m * 0.85 * p_.grip_estimate * kGravity_m_s2 * brake_share(use_now));
  }

  // --- torque allocation, torque vectoring, traction control ---
  std::array<double, kWheels> f_wheel{};
  std::array<double, kWheels> brake{};
  if (f_cmd >= 0.0) {
    const double front_share = std::clamp(0.42 - 1.5 * (p_.aggression - 1.0) - (exiting ? 0.1 * po : 0.0), 0.05, 0.5);
    f_wheel[kFL] = f_wheel[kFR] = 0.5 * front_share * f_cmd;
    f_wheel[kRL] = f_wheel[kRR] = 0.5 * (1.0 - front_share) * f_cmd;
  } else {
    const double regen_ok = std::clamp((s.vx_m_s - 2.0) / 3.0, 0.0, 1.0);
    const double max_regen_per_wheel = c.motor.peak_torque_Nm * c.gear_ratio / R * regen_ok;
    for (std::size_t i = 0; i < kWheels; ++i) {
      const double share = i < 2 ? 0.6 : 0.4;
      const double want = 0.5 * share * f_cmd;  // negative
      const double regen = std::max(want, -max_regen_per_wheel);
      f_wheel[i] = regen;
      brake[i] = (regen - want) * R;  // remaining, as a positive brake torque
    }
  }
  // torque vectoring; an aggressive driver asks it for more yaw than the path needs (oversteer)
  const double tv_gain = 300.0;
  const double r_tv = r_des * (1.0 + over_rotation());
  const double mz = tv_gain * (r_tv - s.r_rad_s);
  const double df = mz / (2.0 * c.track_m());
  f_wheel[kFL] -= df;
  f_wheel[kRL] -= df;
  f_wheel[kFR] += df;
  f_wheel[kRR] += df;

  // stability: the rear-axle sideslip the driver tolerates grows with aggression;
  // beyond it, drive torque is cut and a counter yaw moment applied
  const double beta_rear = s.vx_m_s > 2.0 ? std::atan2(s.vy_m_s - c.lr_m() * s.r_rad_s, s.vx_m_s) : 0.0;
  const double beta_lim = 0.06 + 0.25 * std::max(0.0, p_.aggression - 1.0);
  const double over = std::max(0.0, std::abs(beta_rear) - beta_lim);
  const double cut = std::clamp(1.0 - 20.0 * over, 0.0, 1.0);
  if (over > 0.0) {
    const double dfs = -std::copysign(1.0, beta_rear) * 8000.0 * over;  // opposes the slide's yaw
    f_wheel[kFL] += dfs;
    f_wheel[kFR] -= dfs;
  }
  const double alpha_rear = 0.5 * (std::abs(o.alpha_rad[kRL]) + std::abs(o.alpha_rad[kRR]));
  for (std::size_t i = 0; i < kWheels; ++i) {
    double t = f_wheel[i] * R / (c.gear_ratio * c.motor.efficiency);
    if (t > 0.0 && i >= 2) {
      t *= cut;
    }
    // traction control (PI on slip ratio): drive and regen; the target falls with
    // the slip angle (combined slip leaves less longitudinal grip)
    // on the exit the power-oversteer driver lets the rear spin past the peak
    const double rear_boost = (i >= 2 && exiting) ? 1.0 + po : 1.0;
    const double target = p_.slip_target * rear_boost * std::max(0.3, 1.0 - alpha_rear / 0.2);
    const double kp = 40.0;  // Nm per unit slip above target
    const double slip = o.kappa[i];
    if (t >= 0.0) {
      const double excess = slip - target;
      // the limit falls fast and recovers slowly (at most 80 Nm/s)
      tc_limit_[i] = std::clamp(tc_limit_[i] - dt_s * std::max(-80.0, 600.0 * excess), 0.0, c.motor.peak_torque_Nm);
      const double lim = std::max(0.0, tc_limit_[i] - kp * std::max(0.0, excess));
      t = std::min(t, lim);
    } else {
      const double excess = -slip - target;
      if (excess > 0.0) {
        t = std::min(0.0, t + kp * excess);
        brake[i] = std::max(0.0, brake[i] * (1.0 - 4.0 * excess));
      }
    }
    in.motor_torque_cmd_Nm[i] = t;
    in.brake_cmd_Nm[i] = brake[i];
  }
  return in;
}

}  // namespace velest::sim
